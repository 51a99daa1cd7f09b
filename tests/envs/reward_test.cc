#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "tdaher/envs/reward.h"

namespace tdaher::envs {
namespace {

// A goal pair exactly `d` apart along x.
std::vector<double> at_distance(double d) { return {0.0, 0.0, 0.0, d, 0.0, 0.0}; }

TEST(RewardTest, SparseRewardAndSuccessAroundFiveCentimetres) {
  struct Case {
    double d;
    double reward;
    bool success;
  };
  // reward uses d > 0.05, success uses d < 0.05: at exactly 0.05 reward is 0 but no success
  const Case cases[] = {{0.0, 0, true},         {0.049, 0, true},   {0.0499999, 0, true}, {0.05, 0, false},
                        {0.0500001, -1, false}, {0.051, -1, false}, {0.3, -1, false}};
  for (const Case& c : cases) {
    const std::vector<double> g = at_distance(c.d);
    const double d = goal_distance(g.data(), g.data() + 3);
    double r;
    compute_reward(std::span(g).first(3), std::span(g).last(3), std::span(&r, 1));
    EXPECT_EQ(r, c.reward) << "d = " << d;
    EXPECT_EQ(is_success(g.data(), g.data() + 3), c.success) << "d = " << d;
  }
}

TEST(RewardTest, DenseRewardIsMinusDistance) {
  const std::vector<double> g = at_distance(0.123);
  double r;
  compute_reward(std::span(g).first(3), std::span(g).last(3), std::span(&r, 1), RewardType::kDense);
  EXPECT_NEAR(r, -0.123, 1e-12);
}

TEST(RewardTest, BatchedEqualsPerSample) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  const int n = 1000;
  std::vector<double> ag(3 * n), g(3 * n), batched(n);
  for (int i = 0; i < 3 * n; ++i) {
    ag[i] = 1.0 + u(rng);
    g[i] = 1.0 + u(rng);
  }
  for (RewardType type : {RewardType::kSparse, RewardType::kDense}) {
    compute_reward(std::span<const double>(ag), std::span<const double>(g), std::span(batched), type);
    int positives = 0;
    for (int i = 0; i < n; ++i) {
      double one;
      compute_reward(std::span(ag).subspan(3 * i, 3), std::span(g).subspan(3 * i, 3), std::span(&one, 1), type);
      EXPECT_EQ(batched[i], one) << "sample " << i;
      positives += batched[i] == 0.0;
    }
    if (type == RewardType::kSparse) {
      EXPECT_GT(positives, 0);  // the test covers both outcomes
      EXPECT_LT(positives, n);
    }
  }
}

TEST(RewardTest, FloatBatchMatchesDouble) {
  const std::vector<float> ag = {1.0f, 0.5f, 0.4f, 1.0f, 0.5f, 0.4f};
  const std::vector<float> g = {1.03f, 0.5f, 0.4f, 1.2f, 0.5f, 0.4f};
  std::vector<float> r(2);
  compute_reward(std::span<const float>(ag), std::span<const float>(g), std::span(r));
  EXPECT_EQ(r[0], 0.0f);
  EXPECT_EQ(r[1], -1.0f);
}

TEST(RewardTest, RejectsMismatchedSizes) {
  std::vector<double> ag(6), g(3), r(2);
  EXPECT_THROW(compute_reward(std::span<const double>(ag), std::span<const double>(g), std::span(r)),
               std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::envs
