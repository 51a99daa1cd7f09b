// Holds the ratio of sampled to inserted transitions near a target, as Reverb's
// SampleToInsertRatio does: with diff = samples_per_insert * inserted - sampled, sampling is
// allowed while it keeps diff >= spi * min_size - error_buffer, and inserting while it keeps
// diff <= spi * min_size + error_buffer. Below min_size inserts always pass and samples wait.
// In async training the replay serves a batch only when can_sample() says so, and tells actors
// to pause when can_insert() says no; the learner's update rate then follows the env step rate.
// Counters only: no locks, no blocking (the caller owns both).
#pragma once

#include <cstdint>
#include <stdexcept>

namespace tdaher::replay {

class RateLimiter {
 public:
  RateLimiter(double samples_per_insert, std::int64_t min_size_to_sample, double error_buffer)
      : spi_(samples_per_insert), min_size_(min_size_to_sample), error_buffer_(error_buffer) {
    if (samples_per_insert <= 0) throw std::invalid_argument("rate limiter: samples_per_insert must be > 0");
    if (min_size_to_sample < 1) throw std::invalid_argument("rate limiter: min_size_to_sample must be >= 1");
    if (error_buffer < samples_per_insert) {
      throw std::invalid_argument("rate limiter: error_buffer must be >= samples_per_insert, or inserts deadlock");
    }
  }

  bool can_insert(std::int64_t n) const {
    return inserted_ + n <= min_size_ || diff_after(n, 0) <= spi_ * static_cast<double>(min_size_) + error_buffer_;
  }
  bool can_sample(std::int64_t n) const {
    return inserted_ >= min_size_ && diff_after(0, n) >= spi_ * static_cast<double>(min_size_) - error_buffer_;
  }

  void inserted(std::int64_t n) { inserted_ += n; }
  void sampled(std::int64_t n) { sampled_ += n; }

  std::int64_t inserts() const { return inserted_; }
  std::int64_t samples() const { return sampled_; }
  // Sampled transitions per inserted one so far (0 before any insert).
  double ratio() const { return inserted_ ? static_cast<double>(sampled_) / static_cast<double>(inserted_) : 0.0; }

 private:
  double diff_after(std::int64_t inserts, std::int64_t samples) const {
    return spi_ * static_cast<double>(inserted_ + inserts) - static_cast<double>(sampled_ + samples);
  }

  double spi_;
  std::int64_t min_size_;
  double error_buffer_;
  std::int64_t inserted_ = 0, sampled_ = 0;
};

}  // namespace tdaher::replay
