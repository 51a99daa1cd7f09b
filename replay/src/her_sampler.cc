#include "tdaher/replay/her_sampler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tdaher/util/random.h"

namespace tdaher::replay {

HerSampler::HerSampler(const HerOptions& options, RewardFn reward)
    : future_p_(options.replay_k > 0 ? 1.0 - 1.0 / (1.0 + options.replay_k) : 0.0),
      options_(options),
      reward_(std::move(reward)) {}

namespace {

// A uniform point of the ball of `radius` around the origin (direction from three normals,
// distance radius * U^(1/3)), added to goal[0..2].
void jitter_goal(float* goal, double radius, std::mt19937_64& rng) {
  double d[3], norm = 0;
  for (double& x : d) {
    x = standard_normal(rng);
    norm += x * x;
  }
  norm = std::sqrt(norm);
  const double r = radius * std::cbrt(uniform01(rng));
  if (norm == 0) return;
  for (int i = 0; i < 3; ++i) goal[i] += static_cast<float>(r * d[i] / norm);
}

}  // namespace

void HerSampler::sample(const EpisodeStore& store, int n, std::mt19937_64& rng, const BatchOut& out) const {
  sample_goals(store, n, rng, /*grip_offset=*/-1, out);
}

void HerSampler::sample_reach(const EpisodeStore& store, int n, std::mt19937_64& rng, int grip_offset,
                              const BatchOut& out) const {
  const EpisodeShape& s = store.shape();
  if (grip_offset < 0 || grip_offset + s.goal_dim > s.obs_dim) {
    throw std::invalid_argument("HerSampler::sample_reach: the gripper position is not inside the observation");
  }
  sample_goals(store, n, rng, grip_offset, out);
}

// The task (grip_offset < 0) or the reach sub-task: the same draws of (e, t) and relabelling.
void HerSampler::sample_goals(const EpisodeStore& store, int n, std::mt19937_64& rng, int grip_offset,
                              const BatchOut& out) const {
  check(store, n, out);
  const EpisodeShape& s = store.shape();
  const bool reach = grip_offset >= 0;
  const auto N = static_cast<std::size_t>(n);
  const auto episodes = static_cast<std::uint64_t>(store.size_episodes());
  const int T = s.steps;
  for (std::size_t i = 0; i < N; ++i) {
    const auto e = static_cast<std::int64_t>(rng() % episodes);
    const int t = static_cast<int>(rng() % static_cast<std::uint64_t>(T));
    // draw both uniforms for every sample so the stream does not depend on the outcome
    const bool relabel = uniform01(rng) < future_p_;
    const int future_t = t + 1 + static_cast<int>(uniform01(rng) * (T - t));  // in [t + 1, T]
    const float* goal = reach ? (relabel ? store.o(e, future_t) + grip_offset : store.ag(e, t))
                              : (relabel ? store.ag(e, future_t) : store.g(e, t));
    if (options_.actual_goals && !reach) {  // its draws only when on, so "future" keeps baselines' stream
      const bool actual = uniform01(rng) < 0.5;
      const auto other_e = static_cast<std::int64_t>(rng() % episodes);
      const int other_t = static_cast<int>(rng() % static_cast<std::uint64_t>(T));
      if (relabel && actual) goal = store.g(other_e, other_t);
    }
    const float* achieved = reach ? store.o(e, t + 1) + grip_offset : store.ag(e, t + 1);
    std::copy_n(store.o(e, t), s.obs_dim, &out.o[i * s.obs_dim]);
    std::copy_n(store.o(e, t + 1), s.obs_dim, &out.o2[i * s.obs_dim]);
    std::copy_n(achieved, s.goal_dim, &out.ag2[i * s.goal_dim]);
    std::copy_n(goal, s.goal_dim, &out.g[i * s.goal_dim]);
    std::copy_n(store.u(e, t), s.action_dim, &out.u[i * s.action_dim]);
    jitter(rng, s.goal_dim, &out.g[i * s.goal_dim]);
  }
  reward_(out.ag2, out.g, out.r);
}

void HerSampler::check(const EpisodeStore& store, int n, const BatchOut& out) const {
  const EpisodeShape& s = store.shape();
  const auto N = static_cast<std::size_t>(n);
  if (out.o.size() != N * s.obs_dim || out.o2.size() != N * s.obs_dim || out.g.size() != N * s.goal_dim ||
      out.ag2.size() != N * s.goal_dim || out.u.size() != N * s.action_dim || out.r.size() != N) {
    throw std::invalid_argument("HerSampler::sample: output arrays are not sized for the batch");
  }
  if (store.size_episodes() == 0) throw std::invalid_argument("HerSampler::sample: the store is empty");
}

// GER: with goal_jitter_p, the goal moves by a uniform point of the goal_jitter ball (both draws
// every sample, so the stream does not depend on the outcome); nothing is drawn when it is off.
void HerSampler::jitter(std::mt19937_64& rng, int goal_dim, float* goal) const {
  if (options_.goal_jitter <= 0) return;
  const bool moves = uniform01(rng) < options_.goal_jitter_p;
  float offset[3] = {0, 0, 0};
  jitter_goal(offset, options_.goal_jitter, rng);
  if (moves) {
    for (int k = 0; k < std::min(3, goal_dim); ++k) goal[k] += offset[k];
  }
}

}  // namespace tdaher::replay
