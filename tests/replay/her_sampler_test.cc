#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "replay_test_util.h"
#include "tdaher/envs/reward.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::replay {
namespace {

RewardFn sparse_reward() {
  return
      [](std::span<const float> ag, std::span<const float> g, std::span<float> r) { envs::compute_reward(ag, g, r); };
}

struct Sampled {
  explicit Sampled(int n, const EpisodeShape& s)
      : o(n * s.obs_dim), g(n * s.goal_dim), u(n * s.action_dim), o2(n * s.obs_dim), ag2(n * s.goal_dim), r(n) {}
  BatchOut out() { return {o, g, u, o2, ag2, r}; }
  std::vector<float> o, g, u, o2, ag2, r;
};

EpisodeStore filled_store(int episodes) {
  EpisodeStore store(test_shape(), 100000);
  for (int id = 0; id < episodes; ++id) store.insert(marked_episode(test_shape(), static_cast<float>(id)));
  return store;
}

TEST(HerSamplerTest, FuturePIsOneMinusOneOverOnePlusK) {
  EXPECT_DOUBLE_EQ(HerSampler(4, sparse_reward()).future_p(), 0.8);
  EXPECT_DOUBLE_EQ(HerSampler(0, sparse_reward()).future_p(), 0.0);
}

TEST(HerSamplerTest, RelabelsWithStrictlyFutureAchievedGoalsOfTheSameEpisode) {
  const EpisodeStore store = filled_store(10);
  const HerSampler sampler(4, sparse_reward());
  const int n = 20000;
  Sampled s(n, test_shape());
  std::mt19937_64 rng(3);
  sampler.sample(store, n, rng, s.out());
  int relabelled = 0;
  std::set<int> offsets_seen;
  bool saw_final_state = false;
  for (int i = 0; i < n; ++i) {
    const float episode = s.o[i * 5], t = s.o[i * 5 + 1];
    // o2 and ag2 are the next step of the same episode; u is the action at t
    EXPECT_EQ(s.o2[i * 5], episode);
    EXPECT_EQ(s.o2[i * 5 + 1], t + 1);
    EXPECT_EQ(s.ag2[i * 3 + 1], t + 1);
    EXPECT_EQ(s.u[i * 4 + 1], t);
    if (s.g[i * 3] == -1.0f) continue;  // the original goal
    ++relabelled;
    EXPECT_EQ(s.g[i * 3], episode);
    const float future_t = s.g[i * 3 + 1];
    EXPECT_GE(future_t, t + 1) << "not strictly future";
    EXPECT_LE(future_t, 50.0f);
    offsets_seen.insert(static_cast<int>(future_t - t));
    saw_final_state |= future_t == 50.0f;
  }
  EXPECT_NEAR(static_cast<double>(relabelled) / n, 0.8, 0.01);
  EXPECT_TRUE(offsets_seen.count(1));
  EXPECT_TRUE(saw_final_state);
}

TEST(HerSamplerTest, RewardsAreRecomputedForTheSampledGoals) {
  const EpisodeStore store = filled_store(4);
  const HerSampler sampler(4, sparse_reward());
  const int n = 5000;
  Sampled s(n, test_shape());
  std::mt19937_64 rng(5);
  sampler.sample(store, n, rng, s.out());
  int zero_rewards = 0;
  for (int i = 0; i < n; ++i) {
    float expected;
    envs::compute_reward(std::span<const float>(&s.ag2[i * 3], 3), std::span<const float>(&s.g[i * 3], 3),
                         std::span(&expected, 1));
    EXPECT_EQ(s.r[i], expected);
    zero_rewards += s.r[i] == 0.0f;
  }
  // goals one step ahead are exactly the next achieved goal's neighbours: some reach reward 0
  EXPECT_GT(zero_rewards, 0);
}

TEST(HerSamplerTest, NoneKeepsTheOriginalGoals) {
  const EpisodeStore store = filled_store(3);
  const HerSampler sampler(0, sparse_reward());
  Sampled s(1000, test_shape());
  std::mt19937_64 rng(1);
  sampler.sample(store, 1000, rng, s.out());
  for (float g : s.g) EXPECT_EQ(g, -1.0f);
}

TEST(HerSamplerTest, TheSameSeedGivesTheSameBatch) {
  const EpisodeStore store = filled_store(8);
  const HerSampler sampler(4, sparse_reward());
  Sampled a(512, test_shape()), b(512, test_shape());
  std::mt19937_64 ra(11), rb(11);
  sampler.sample(store, 512, ra, a.out());
  sampler.sample(store, 512, rb, b.out());
  EXPECT_EQ(a.o, b.o);
  EXPECT_EQ(a.g, b.g);
  EXPECT_EQ(a.r, b.r);
}

// futureactual with k = 4: 0.4 future achieved goals, 0.4 desired goals of a uniform stored
// transition (of 10 episodes, so 1 in 10 of those is the episode's own), 0.2 the own goal.
TEST(HerSamplerTest, FutureActualTakesHalfTheRelabelledGoalsFromStoredDesiredGoals) {
  EpisodeStore store(test_shape(), 100000);
  for (int id = 0; id < 10; ++id) {
    Episode ep = marked_episode(test_shape(), static_cast<float>(id));
    for (std::size_t t = 0; t < ep.g.size() / 3; ++t) ep.g[3 * t] = -2.0f - static_cast<float>(id);  // its own goal
    store.insert(ep);
  }
  HerOptions options;
  options.actual_goals = true;
  const HerSampler sampler(options, sparse_reward());
  const int n = 40000;
  Sampled s(n, test_shape());
  std::mt19937_64 rng(9);
  sampler.sample(store, n, rng, s.out());
  int future = 0, own = 0, other = 0;
  for (int i = 0; i < n; ++i) {
    const float episode = s.o[i * 5], g0 = s.g[i * 3];
    if (g0 >= 0) {
      ++future;
      EXPECT_EQ(g0, episode);
    } else if (g0 == -2.0f - episode) {
      ++own;
    } else {
      ++other;
      EXPECT_LE(g0, -2.0f);
      EXPECT_GE(g0, -11.0f);
    }
  }
  EXPECT_NEAR(future / double{n}, 0.4, 0.01);
  EXPECT_NEAR(own / double{n}, 0.2 + 0.04, 0.01);
  EXPECT_NEAR(other / double{n}, 0.36, 0.01);
}

// GER: with probability p a goal moves by a uniform point of the ball of the radius; rewards are
// those of the moved goals. The marked goals, (-1, -1, -1) or (id, t, 0.5), lie on a grid far
// coarser than the ball, so each sampled goal tells where it came from.
TEST(HerSamplerTest, GoalJitterMovesGoalsUniformlyWithinTheBall) {
  const EpisodeStore store = filled_store(10);
  HerOptions options;
  options.goal_jitter = 0.05;
  options.goal_jitter_p = 0.8;
  const int n = 20000;
  Sampled s(n, test_shape());
  std::mt19937_64 rng(4);
  HerSampler(options, sparse_reward()).sample(store, n, rng, s.out());
  int moved = 0, inner = 0;
  double sum_r = 0, sum_sq[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const float* g = &s.g[i * 3];
    const double origin[3] = {std::round(g[0]), std::round(g[1]), g[2] > 0 ? 0.5 : -1.0};
    double d2 = 0, d[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = double{g[k]} - origin[k];
      d2 += d[k] * d[k];
    }
    const double r = std::sqrt(d2);
    EXPECT_LE(r, 0.05 + 1e-5);
    if (r > 1e-6) {
      ++moved;
      sum_r += r;
      inner += r < 0.05 * std::cbrt(0.5);  // half the ball's volume
      for (int k = 0; k < 3; ++k) sum_sq[k] += d[k] * d[k];
    }
    float expected;
    envs::compute_reward(std::span<const float>(&s.ag2[i * 3], 3), std::span<const float>(g, 3),
                         std::span(&expected, 1));
    EXPECT_EQ(s.r[i], expected);
  }
  const auto m = static_cast<double>(moved);
  EXPECT_NEAR(m / n, 0.8, 0.01);
  EXPECT_NEAR(sum_r / m, 0.75 * 0.05, 0.001);  // E[R U^(1/3)] = 3R/4
  EXPECT_NEAR(inner / m, 0.5, 0.015);
  for (double sq : sum_sq) EXPECT_NEAR(sq / m, 0.05 * 0.05 / 5, 0.00003);  // E[x^2] = R^2 / 5 per axis
}

// The reach batch of RHER's relay: the achieved goal is the gripper (here o[0..2] = (id, t, 0.25)),
// the goal the object at t (ag[t] = (id, t, 0.5)) or, relabelled, the gripper at a future t'.
TEST(HerSamplerTest, ReachBatchesTakeTheGripperAsAchievedGoalAndTheObjectOrAFutureGripperAsGoal) {
  const EpisodeStore store = filled_store(10);
  const HerSampler sampler(4, sparse_reward());
  const int n = 20000;
  Sampled s(n, test_shape());
  std::mt19937_64 rng(5);
  sampler.sample_reach(store, n, rng, /*grip_offset=*/0, s.out());
  int relabelled = 0, reached = 0;
  for (int i = 0; i < n; ++i) {
    const float episode = s.o[i * 5], t = s.o[i * 5 + 1];
    EXPECT_EQ(s.o2[i * 5 + 1], t + 1);
    EXPECT_EQ(s.u[i * 4 + 1], t);
    // achieved: the gripper of the next state
    EXPECT_EQ(s.ag2[i * 3], episode);
    EXPECT_EQ(s.ag2[i * 3 + 1], t + 1);
    EXPECT_EQ(s.ag2[i * 3 + 2], 0.25f);
    EXPECT_EQ(s.g[i * 3], episode);
    if (s.g[i * 3 + 2] == 0.5f) {  // the object at t
      EXPECT_EQ(s.g[i * 3 + 1], t);
      EXPECT_EQ(s.r[i], -1.0f);
      continue;
    }
    ++relabelled;
    EXPECT_EQ(s.g[i * 3 + 2], 0.25f);  // a gripper position
    const float future_t = s.g[i * 3 + 1];
    EXPECT_GE(future_t, t + 1);
    EXPECT_LE(future_t, 50.0f);
    EXPECT_EQ(s.r[i], future_t == t + 1 ? 0.0f : -1.0f);
    reached += s.r[i] == 0.0f;
  }
  EXPECT_NEAR(relabelled / static_cast<double>(n), 0.8, 0.01);
  EXPECT_GT(reached, 0);
  EXPECT_THROW(sampler.sample_reach(store, n, rng, /*grip_offset=*/3, s.out()), std::invalid_argument);
}

TEST(HerSamplerTest, RejectsMisSizedOutputAndEmptyStores) {
  const HerSampler sampler(4, sparse_reward());
  Sampled s(10, test_shape());
  std::mt19937_64 rng(1);
  EXPECT_THROW(sampler.sample(filled_store(1), 11, rng, s.out()), std::invalid_argument);
  EpisodeStore empty(test_shape(), 1000);
  EXPECT_THROW(sampler.sample(empty, 10, rng, s.out()), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::replay
