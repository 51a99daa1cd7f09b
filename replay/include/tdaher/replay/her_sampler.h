// Hindsight Experience Replay "future" sampling (baselines her/her_sampler.py): a transition
// (e, t) uniform over the store; with probability future_p its goal is replaced by the achieved
// goal of a strictly later state t' in [t + 1, T]; rewards are recomputed for the batch.
// Two options, both off by default (and then the draws are baselines' exactly):
// - "futureactual" (mrl): half of the relabelled goals are instead the desired goal of a uniform
//   random transition of the store (another episode's task), so k = 4 gives mrl's
//   futureactual_2_2 mix: 0.4 future, 0.4 actual, 0.2 the episode's own goal;
// - goal jitter (GER, Yang et al.): with probability p the goal moves by a uniform point of a
//   ball of the given radius (the success threshold: 0.05 m) before the rewards are computed.
#pragma once

#include <functional>
#include <random>
#include <span>

#include "tdaher/replay/episode_store.h"

namespace tdaher::replay {

// Row-major outputs for n transitions: o, o2 (n x obs), g, ag2 (n x goal), u (n x action), r (n).
struct BatchOut {
  std::span<float> o, g, u, o2, ag2, r;
};

// rewards[i] for achieved goals ag (n x 3) against goals g (n x 3): the task's compute_reward.
using RewardFn = std::function<void(std::span<const float> ag, std::span<const float> g, std::span<float> rewards)>;

struct HerOptions {
  int replay_k = 4;            // 0 disables relabelling ("none"); otherwise p = 1 - 1 / (1 + k)
  bool actual_goals = false;   // futureactual: half of the relabelled goals from other episodes
  double goal_jitter = 0;      // radius of the goal jitter ball (0: none)
  double goal_jitter_p = 0.8;  // probability that a sampled goal is jittered (config her.goal_jitter_p)
};

class HerSampler {
 public:
  HerSampler(const HerOptions& options, RewardFn reward);
  HerSampler(int replay_k, RewardFn reward) : HerSampler(HerOptions{replay_k}, std::move(reward)) {}

  // Probability that a sampled goal is relabelled (future, or actual with futureactual).
  double future_p() const { return future_p_; }

  // Fills `out` with n transitions sampled from `store` (which must hold an episode).
  // Throws std::invalid_argument if the output spans are not sized for n.
  void sample(const EpisodeStore& store, int n, std::mt19937_64& rng, const BatchOut& out) const;

  // RHER's reach batch (learner/relay.h): the same draws of (e, t) and relabelling, for the
  // sub-task "gripper to the object". The achieved goal is the gripper position, obs[grip_offset
  // .. + 2]: ag2 is that of o2; the goal is the object position ag at t, or, relabelled, the
  // gripper position at the future t'. Rewards from the same reward function; jitter as sample().
  void sample_reach(const EpisodeStore& store, int n, std::mt19937_64& rng, int grip_offset, const BatchOut& out) const;

 private:
  void sample_goals(const EpisodeStore& store, int n, std::mt19937_64& rng, int grip_offset, const BatchOut& out) const;
  void check(const EpisodeStore& store, int n, const BatchOut& out) const;
  void jitter(std::mt19937_64& rng, int goal_dim, float* goal) const;

  double future_p_;
  HerOptions options_;
  RewardFn reward_;
};

}  // namespace tdaher::replay
