#include "tdaher/replay/her_sampler.h"

#include <algorithm>
#include <stdexcept>

#include "tdaher/envs/random.h"

namespace tdaher::replay {

HerSampler::HerSampler(int replay_k, RewardFn reward)
    : future_p_(replay_k > 0 ? 1.0 - 1.0 / (1.0 + replay_k) : 0.0), reward_(std::move(reward)) {}

void HerSampler::sample(const EpisodeStore& store, int n, std::mt19937_64& rng, const BatchOut& out) const {
  const EpisodeShape& s = store.shape();
  const auto N = static_cast<std::size_t>(n);
  if (out.o.size() != N * s.obs_dim || out.o2.size() != N * s.obs_dim || out.g.size() != N * s.goal_dim ||
      out.ag2.size() != N * s.goal_dim || out.u.size() != N * s.action_dim || out.r.size() != N) {
    throw std::invalid_argument("HerSampler::sample: output arrays are not sized for the batch");
  }
  if (store.size_episodes() == 0) throw std::invalid_argument("HerSampler::sample: the store is empty");
  const auto episodes = static_cast<std::uint64_t>(store.size_episodes());
  const int T = s.steps;
  for (std::size_t i = 0; i < N; ++i) {
    const auto e = static_cast<std::int64_t>(rng() % episodes);
    const int t = static_cast<int>(rng() % static_cast<std::uint64_t>(T));
    // draw both uniforms for every sample so the stream does not depend on the outcome
    const bool relabel = uniform01(rng) < future_p_;
    const int future_t = t + 1 + static_cast<int>(uniform01(rng) * (T - t));  // in [t + 1, T]
    const float* goal = relabel ? store.ag(e, future_t) : store.g(e, t);
    std::copy_n(store.o(e, t), s.obs_dim, &out.o[i * s.obs_dim]);
    std::copy_n(store.o(e, t + 1), s.obs_dim, &out.o2[i * s.obs_dim]);
    std::copy_n(store.ag(e, t + 1), s.goal_dim, &out.ag2[i * s.goal_dim]);
    std::copy_n(goal, s.goal_dim, &out.g[i * s.goal_dim]);
    std::copy_n(store.u(e, t), s.action_dim, &out.u[i * s.action_dim]);
  }
  reward_(out.ag2, out.g, out.r);
}

}  // namespace tdaher::replay
