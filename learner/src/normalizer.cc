#include "tdaher/learner/normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace tdaher::learner {

NormalizerStats::NormalizerStats(int dim)
    : sum(static_cast<std::size_t>(dim), 0.0), sumsq(static_cast<std::size_t>(dim), 0.0) {}

void NormalizerStats::add(const float* x, int n) {
  const std::size_t d = sum.size();
  for (int row = 0; row < n; ++row, x += d) {
    for (std::size_t i = 0; i < d; ++i) {
      const double value = x[i];
      sum[i] += value;
      sumsq[i] += value * value;
    }
  }
  count += n;
}

void NormalizerStats::merge(const NormalizerStats& other) {
  if (other.dim() != dim()) {
    throw std::invalid_argument("NormalizerStats::merge: dimension " + std::to_string(other.dim()) +
                                " != " + std::to_string(dim()));
  }
  for (std::size_t i = 0; i < sum.size(); ++i) {
    sum[i] += other.sum[i];
    sumsq[i] += other.sumsq[i];
  }
  count += other.count;
}

void normalize_columns(Eigen::Ref<Eigen::MatrixXf> columns, std::span<const float> mean, std::span<const float> stddev,
                       float clip) {
  const auto d = static_cast<Eigen::Index>(mean.size());
  const Eigen::Map<const Eigen::ArrayXf> m(mean.data(), d), s(stddev.data(), d);
  columns.array() = ((columns.array().colwise() - m).colwise() / s).max(-clip).min(clip);
}

Normalizer::Normalizer(int dim, float eps, float clip)
    : eps_(eps),
      clip_(clip),
      stats_(dim),
      mean_(static_cast<std::size_t>(dim), 0.0f),
      stddev_(static_cast<std::size_t>(dim), 1.0f) {}

void Normalizer::recompute_stats() {
  if (stats_.count <= 0.0) return;
  const double floor = static_cast<double>(eps_) * eps_;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    const double mean = stats_.sum[i] / stats_.count;
    const double variance = stats_.sumsq[i] / stats_.count - mean * mean;
    mean_[i] = static_cast<float>(mean);
    stddev_[i] = static_cast<float>(std::sqrt(std::max(floor, variance)));
  }
}

void Normalizer::normalize(std::span<const float> x, std::span<float> out) const {
  if (x.size() != mean_.size() || out.size() != mean_.size()) {
    throw std::invalid_argument("Normalizer::normalize: sample size != dim()");
  }
  std::copy(x.begin(), x.end(), out.begin());
  normalize(Eigen::Map<Eigen::MatrixXf>(out.data(), dim(), 1));
}

void Normalizer::normalize(Eigen::Ref<Eigen::MatrixXf> columns) const {
  if (columns.rows() != dim()) {
    throw std::invalid_argument("Normalizer::normalize: columns have " + std::to_string(columns.rows()) +
                                " rows, dim() is " + std::to_string(dim()));
  }
  normalize_columns(columns, mean_, stddev_, clip_);
}

void Normalizer::restore(NormalizerStats stats, std::vector<float> mean, std::vector<float> stddev) {
  if (stats.dim() != dim() || stats.sumsq.size() != stats.sum.size() || mean.size() != mean_.size() ||
      stddev.size() != stddev_.size()) {
    throw std::invalid_argument("Normalizer::restore: state does not match dim()");
  }
  stats_ = std::move(stats);
  mean_ = std::move(mean);
  stddev_ = std::move(stddev);
}

}  // namespace tdaher::learner
