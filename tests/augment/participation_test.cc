#include <gtest/gtest.h>

#include "tdaher/augment/participation.h"

namespace tdaher::augment {
namespace {

// Algorithm 1 on a scripted metric: R_target 0.8, R_threshold 0, n_steps 4 -> the threshold
// climbs 0.2 per step and eps falls 0.25 per step, at most one step per observation.
TEST(ParticipationTest, RewardBasedFollowsAlgorithmOne) {
  RewardBasedSchedule s(/*r_target=*/0.8, /*r_threshold=*/0.0, /*n_steps=*/4);
  EXPECT_DOUBLE_EQ(s.epsilon(), 1.0);
  const double metric[] = {0.0, 0.1, 0.1, 0.9, 0.9, 0.5, 0.55, 0.7, 0.9, 1.0, 1.0};
  const double expected_eps[] = {1.0, 0.75, 0.75, 0.5, 0.25, 0.25, 0.25, 0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < 11; ++i) {
    s.observe(metric[i]);
    EXPECT_DOUBLE_EQ(s.epsilon(), expected_eps[i]) << "after observation " << i << " (" << metric[i] << ")";
  }
  EXPECT_NEAR(s.threshold(), 0.8, 1e-12);  // eps reaches 0 exactly when the threshold reaches R_target
  EXPECT_EQ(s.steps_taken(), 4);
}

TEST(ParticipationTest, StrictlyAboveTheThresholdMoves) {
  RewardBasedSchedule s(1.0, 0.5, 5);
  s.observe(0.5);  // equal is not enough ("R_last > R_threshold")
  EXPECT_DOUBLE_EQ(s.epsilon(), 1.0);
  s.observe(0.51);
  EXPECT_DOUBLE_EQ(s.epsilon(), 0.8);
  EXPECT_NEAR(s.threshold(), 0.6, 1e-12);
}

TEST(ParticipationTest, ConstantAndExponential) {
  ConstantSchedule c(0.3);
  c.observe(1.0);
  EXPECT_DOUBLE_EQ(c.epsilon(), 0.3);
  ExponentialSchedule e(1.0, 0.5);
  e.observe(0);
  e.observe(0);
  EXPECT_DOUBLE_EQ(e.epsilon(), 0.25);
  EXPECT_THROW(RewardBasedSchedule(1, 0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::augment
