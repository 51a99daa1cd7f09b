// Hindsight Experience Replay "future" sampling (baselines her/her_sampler.py): a transition
// (e, t) uniform over the store; with probability future_p its goal is replaced by the achieved
// goal of a strictly later state t' in [t + 1, T]; rewards are recomputed for the batch.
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

class HerSampler {
 public:
  // replay_k = 0 disables relabelling ("none"); otherwise future_p = 1 - 1 / (1 + k).
  HerSampler(int replay_k, RewardFn reward);

  double future_p() const { return future_p_; }

  // Fills `out` with n transitions sampled from `store` (which must hold an episode).
  // Throws std::invalid_argument if the output spans are not sized for n.
  void sample(const EpisodeStore& store, int n, std::mt19937_64& rng, const BatchOut& out) const;

 private:
  double future_p_;
  RewardFn reward_;
};

}  // namespace tdaher::replay
