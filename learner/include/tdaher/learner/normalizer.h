// Running mean/std normaliser of baselines HER (her/normalizer.py). Statistics are plain sums,
// so the ones gathered by many actors merge into one normaliser exactly.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace tdaher::learner {

// Per-dimension sum and sum of squares, and the row count, in double precision.
struct NormalizerStats {
  std::vector<double> sum;
  std::vector<double> sumsq;
  double count = 0.0;

  explicit NormalizerStats(int dim = 0);
  int dim() const { return static_cast<int>(sum.size()); }
  // Adds n rows of dim() values each (row-major).
  void add(const float* x, int n);
  // Throws std::invalid_argument if other.dim() != dim().
  void merge(const NormalizerStats& other);
};

// In place on each column: x = clip((x - mean) / stddev, -clip, clip).
void normalize_columns(Eigen::Ref<Eigen::MatrixXf> columns, std::span<const float> mean, std::span<const float> stddev,
                       float clip);

// mean = sum / count, stddev = sqrt(max(eps^2, sumsq / count - mean^2)), computed only by
// recompute_stats(), so normalisation is stable between explicit syncs as in baselines.
// Until the first recompute_stats() with data, mean is 0 and stddev 1. Unlike baselines, which
// starts count at 1 (a phantom all-zero row), the statistics hold only the rows added.
// Inputs are normalised as given; the caller clips raw observations first (Ddpg does).
class Normalizer {
 public:
  explicit Normalizer(int dim, float eps = 0.01f, float clip = 5.0f);

  int dim() const { return stats_.dim(); }
  float clip() const { return clip_; }
  void update(const float* x, int n) { stats_.add(x, n); }  // n rows of dim() values
  void merge(const NormalizerStats& stats) { stats_.merge(stats); }
  void recompute_stats();

  const NormalizerStats& stats() const { return stats_; }
  std::span<const float> mean() const { return mean_; }
  std::span<const float> stddev() const { return stddev_; }

  void normalize(std::span<const float> x, std::span<float> out) const;  // one sample
  void normalize(Eigen::Ref<Eigen::MatrixXf> columns) const;             // dim x batch, in place

  // Puts back a checkpointed state; throws std::invalid_argument on a dimension mismatch.
  void restore(NormalizerStats stats, std::vector<float> mean, std::vector<float> stddev);

 private:
  float eps_;
  float clip_;
  NormalizerStats stats_;
  std::vector<float> mean_;
  std::vector<float> stddev_;
};

}  // namespace tdaher::learner
