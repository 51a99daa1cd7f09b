#include <gtest/gtest.h>

#include <cmath>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/augment/augmenter.h"

namespace tdaher::augment {
namespace {

const envs::TaskSpec& push() { return *envs::find_task("FetchPush"); }

replay::RewardFn sparse() {
  return
      [](std::span<const float> ag, std::span<const float> g, std::span<float> r) { envs::compute_reward(ag, g, r); };
}

// A HER batch of real FetchPush transitions (random-policy episodes).
struct Batch {
  explicit Batch(int size) : n(size), o(size * 25), g(size * 3), u(size * 4), o2(size * 25), ag2(size * 3), r(size) {}
  replay::BatchOut out() { return {o, g, u, o2, ag2, r}; }
  int n;
  std::vector<float> o, g, u, o2, ag2, r;
};

Batch sampled_batch(int n) {
  replay::EpisodeStore store({25, 3, 4, 50}, 20 * 50);
  learner::DdpgConfig dc;
  dc.obs_dim = 25, dc.goal_dim = 3, dc.action_dim = 4;
  actor::RolloutWorker worker(push(), envs::RewardType::kSparse, dc, {1.0, 0.2}, false, 3);
  for (int i = 0; i < 20; ++i) store.insert(worker.run_episode(true).episode);
  Batch b(n);
  std::mt19937_64 rng(4);
  replay::HerSampler(4, sparse()).sample(store, n, rng, b.out());
  return b;
}

TEST(AugmenterTest, ProbabilityIsTheSampleTimeFormOfMCopies) {
  EXPECT_DOUBLE_EQ(Augmenter::probability(1.0, 1), 0.5);
  EXPECT_DOUBLE_EQ(Augmenter::probability(1.0, 4), 0.8);
  EXPECT_DOUBLE_EQ(Augmenter::probability(0.5, 2), 0.5);
  EXPECT_DOUBLE_EQ(Augmenter::probability(0.0, 4), 0.0);
}

TEST(AugmenterTest, ZeroParticipationLeavesTheBatchUntouched) {
  Batch b = sampled_batch(512);
  const Batch before = b;
  Augmenter aug(push().layout, {}, 4, sparse());
  std::mt19937_64 rng(1);
  aug.apply(0.0, b.out(), rng);
  EXPECT_EQ(b.o, before.o);
  EXPECT_EQ(b.o2, before.o2);
  EXPECT_EQ(b.u, before.u);
  EXPECT_EQ(b.g, before.g);
  EXPECT_EQ(b.r, before.r);
  EXPECT_EQ(aug.counts().augmented, 0);
}

TEST(AugmenterTest, RewardsSurviveTheTransformAndActionsStayInBounds) {
  Batch b = sampled_batch(4000);
  const Batch before = b;
  TransformRanges ranges;
  ranges.rotate_max_deg = 45;
  Augmenter aug(push().layout, ranges, 1000, sparse());  // p ~ 1
  std::mt19937_64 rng(2);
  aug.apply(1.0, b.out(), rng);
  const AugmentCounts& c = aug.counts();
  EXPECT_EQ(c.sampled, 4000);
  EXPECT_GT(c.augmented, 3800);
  EXPECT_GT(c.resampled, 0);  // 45 degrees turns many full actions out of the box
  EXPECT_LE(c.augmented + c.rejected, c.sampled);
  int moved = 0;
  for (int i = 0; i < b.n; ++i) {
    for (int k = 0; k < 4; ++k) {
      EXPECT_LE(std::abs(b.u[i * 4 + k]), 1.0f);
    }
    // isometry: the goal distance and so the reward are unchanged (float rounding aside)
    const double d0 = std::hypot(before.ag2[i * 3] - before.g[i * 3], before.ag2[i * 3 + 1] - before.g[i * 3 + 1],
                                 before.ag2[i * 3 + 2] - before.g[i * 3 + 2]);
    const double d1 =
        std::hypot(b.ag2[i * 3] - b.g[i * 3], b.ag2[i * 3 + 1] - b.g[i * 3 + 1], b.ag2[i * 3 + 2] - b.g[i * 3 + 2]);
    EXPECT_NEAR(d0, d1, 2e-6);
    if (std::abs(d0 - 0.05) > 1e-5) {
      EXPECT_EQ(b.r[i], before.r[i]) << "transition " << i;
    }
    // o2's achieved goal (object position) moved with the transition's own goal
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.o2[i * 25 + 3 + k], b.ag2[i * 3 + k], 1e-6);
    moved += b.o[i * 25] != before.o[i * 25];
  }
  EXPECT_GT(moved, 3800);
}

TEST(AugmenterTest, UnfittableActionsAreRejectedAndCounted) {
  Batch b = sampled_batch(200);
  for (int i = 0; i < b.n; ++i) b.u[i * 4] = b.u[i * 4 + 1] = 1.0f;  // a corner: any rotation leaves the box
  TransformRanges ranges;
  ranges.mirror = false;
  ranges.translate = false;
  ranges.rotate_max_deg = 30;
  ranges.max_resample = 3;
  Augmenter aug(push().layout, ranges, 1000, sparse());
  const Batch before = b;
  std::mt19937_64 rng(5);
  aug.apply(1.0, b.out(), rng);
  EXPECT_GT(aug.counts().rejected, 0);
  // a rejected transition used every re-draw; a full corner fits no rotation but the zero one
  EXPECT_GE(aug.counts().resampled, 3 * aug.counts().rejected);
  EXPECT_EQ(aug.counts().augmented, 0);
  EXPECT_EQ(b.o, before.o);  // rejected transitions stay as they were
  EXPECT_EQ(b.u, before.u);
}

}  // namespace
}  // namespace tdaher::augment
