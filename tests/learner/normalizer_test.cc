#include "tdaher/learner/normalizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "test_data.h"

namespace tdaher::learner {
namespace {

using testing::uniform;

// n rows of 3 columns with means (10, -3, 0) and spreads (2, 0.5, 1).
std::vector<float> shifted_rows(int n, std::uint64_t seed) {
  std::vector<float> rows = uniform(static_cast<std::size_t>(n) * 3, -1.0f, 1.0f, seed);
  for (std::size_t i = 0; i < rows.size(); i += 3) {
    rows[i] = 10.0f + 2.0f * rows[i];
    rows[i + 1] = -3.0f + 0.5f * rows[i + 1];
  }
  return rows;
}

TEST(NormalizerTest, MeanAndStddevMatchDirectComputation) {
  const int n = 1000;
  const std::vector<float> rows = shifted_rows(n, 1);
  Normalizer normalizer(3);
  normalizer.update(rows.data(), n);
  normalizer.recompute_stats();
  for (int d = 0; d < 3; ++d) {
    double sum = 0, sq = 0;
    for (int i = 0; i < n; ++i) sum += rows[static_cast<std::size_t>(i * 3 + d)];
    const double mean = sum / n;
    for (int i = 0; i < n; ++i) {
      const double e = rows[static_cast<std::size_t>(i * 3 + d)] - mean;
      sq += e * e;
    }
    EXPECT_NEAR(normalizer.mean()[d], mean, 1e-5 * (1 + std::abs(mean))) << d;
    EXPECT_NEAR(normalizer.stddev()[d], std::sqrt(sq / n), 1e-5) << d;
  }
  EXPECT_EQ(normalizer.stats().count, n);
}

TEST(NormalizerTest, IdentityUntilTheFirstRecomputeWithData) {
  Normalizer normalizer(3);
  normalizer.recompute_stats();  // no data yet: nothing to compute from
  const std::vector<float> rows = shifted_rows(10, 2);
  normalizer.update(rows.data(), 10);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(normalizer.mean()[d], 0.0f);
    EXPECT_EQ(normalizer.stddev()[d], 1.0f);
  }
  std::vector<float> out(3);
  normalizer.normalize(std::vector<float>{0.5f, -2.0f, 7.0f}, out);
  EXPECT_EQ(out, (std::vector<float>{0.5f, -2.0f, 5.0f}));  // only the clip applies
}

TEST(NormalizerTest, StddevIsFlooredAtEps) {
  Normalizer normalizer(1, 0.05f);
  const std::vector<float> constant(20, 4.0f);
  normalizer.update(constant.data(), 20);
  normalizer.recompute_stats();
  EXPECT_FLOAT_EQ(normalizer.mean()[0], 4.0f);
  EXPECT_FLOAT_EQ(normalizer.stddev()[0], 0.05f);
}

TEST(NormalizerTest, MergedStatsEqualUpdateOnTheConcatenation) {
  const std::vector<float> a = shifted_rows(300, 3), b = shifted_rows(500, 4);
  NormalizerStats from_a(3), from_b(3);
  from_a.add(a.data(), 300);
  from_b.add(b.data(), 500);
  Normalizer merged(3);
  merged.merge(from_a);
  merged.merge(from_b);
  merged.recompute_stats();

  std::vector<float> both = a;
  both.insert(both.end(), b.begin(), b.end());
  Normalizer direct(3);
  direct.update(both.data(), 800);
  direct.recompute_stats();

  EXPECT_EQ(merged.stats().count, direct.stats().count);
  for (int d = 0; d < 3; ++d) {
    const double scale = std::abs(direct.stats().sumsq[d]);
    EXPECT_NEAR(merged.stats().sum[d], direct.stats().sum[d], 1e-12 * scale) << d;
    EXPECT_NEAR(merged.stats().sumsq[d], direct.stats().sumsq[d], 1e-12 * scale) << d;
    EXPECT_FLOAT_EQ(merged.mean()[d], direct.mean()[d]) << d;
    EXPECT_FLOAT_EQ(merged.stddev()[d], direct.stddev()[d]) << d;
  }
  EXPECT_THROW(merged.merge(NormalizerStats(2)), std::invalid_argument);
}

TEST(NormalizerTest, NormalizeCentresScalesAndClips) {
  Normalizer normalizer(1, 0.01f, 5.0f);
  const std::vector<float> rows = {1.0f, 3.0f};  // mean 2, stddev 1
  normalizer.update(rows.data(), 2);
  normalizer.recompute_stats();
  std::vector<float> out(1);
  const std::vector<std::pair<float, float>> cases = {{2.0f, 0.0f}, {3.5f, 1.5f},   {-1.0f, -3.0f},
                                                      {7.0f, 5.0f}, {100.0f, 5.0f}, {-9.0f, -5.0f}};
  for (const auto& [x, expected] : cases) {
    normalizer.normalize(std::vector<float>{x}, out);
    EXPECT_FLOAT_EQ(out[0], expected) << "x = " << x;
  }
}

TEST(NormalizerTest, BatchNormalizeMatchesOneSampleAtATime) {
  const std::vector<float> rows = shifted_rows(50, 5);
  Normalizer normalizer(3, 0.01f, 1.5f);  // a tight clip so some entries clip
  normalizer.update(rows.data(), 50);
  normalizer.recompute_stats();
  Eigen::MatrixXf columns = Eigen::Map<const Eigen::MatrixXf>(rows.data(), 3, 50);
  normalizer.normalize(columns);
  std::vector<float> out(3);
  for (int i = 0; i < 50; ++i) {
    normalizer.normalize(std::span<const float>(rows).subspan(static_cast<std::size_t>(3 * i), 3), out);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(columns(d, i), out[static_cast<std::size_t>(d)]);
  }
  EXPECT_EQ(columns.cwiseAbs().maxCoeff(), 1.5f);
  Eigen::MatrixXf wrong_rows(2, 4);
  EXPECT_THROW(normalizer.normalize(wrong_rows), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::learner
