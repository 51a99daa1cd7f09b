#include "tdaher/nodes/wire_checks.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include "tdaher/util/finite.h"

namespace tdaher::nodes {

void Drops::fill(dds::NodeStatus& s) const {
  s.dropped = static_cast<std::uint64_t>(total());
  s.dropped_foreign = static_cast<std::uint64_t>(foreign.load());
  s.dropped_invalid = static_cast<std::uint64_t>(invalid.load());
  s.dropped_unexpected = static_cast<std::uint64_t>(unexpected.load());
}

std::string Drops::text() const {
  return std::to_string(total()) + " dropped (" + std::to_string(foreign.load()) + " of another run instance, " +
         std::to_string(invalid.load()) + " invalid, " + std::to_string(unexpected.load()) + " unexpected, " +
         std::to_string(unsent.load()) + " unsent)";
}

namespace {

void check_bound(const char* what, const std::vector<float>& values, float bound) {
  const auto it = std::find_if(values.begin(), values.end(), [&](float x) { return std::fabs(x) > bound; });
  if (it != values.end()) {
    throw std::invalid_argument(std::string("episode ") + what + " holds " + std::to_string(*it) + ", beyond +-" +
                                std::to_string(bound));
  }
}

// The return the episode's own goals give: sum over t of reward(ag[t+1], g[t]).
void check_return(const dds::Episode& m, const replay::RewardFn& reward) {
  const std::size_t T = m.steps, gd = m.goal_dim;
  std::vector<float> r(T);
  reward(std::span<const float>(m.ag).subspan(gd, T * gd), std::span<const float>(m.g).first(T * gd), r);
  double sum = 0;
  for (const float x : r) sum += x;
  if (std::fabs(sum - m.episode_return) > kReturnTolerance + 1e-3 * std::fabs(sum)) {
    throw std::invalid_argument("episode_return " + std::to_string(m.episode_return) + " disagrees with its goals' " +
                                std::to_string(sum));
  }
}

}  // namespace

replay::Episode to_replay_episode(const dds::Episode& m, const std::string& run, const EpisodeCheck& check) {
  if (m.run != run) throw std::invalid_argument("episode of run '" + m.run + "', expected '" + run + "'");
  const auto expect = [](const char* what, std::uint32_t got, int want) {
    if (got != static_cast<std::uint32_t>(want)) {
      throw std::invalid_argument(std::string("episode ") + what + " " + std::to_string(got) + ", expected " +
                                  std::to_string(want));
    }
  };
  expect("obs_dim", m.obs_dim, check.task.obs_dim());
  expect("goal_dim", m.goal_dim, envs::kGoalDim);
  expect("action_dim", m.action_dim, envs::kActionDim);
  expect("steps", m.steps, envs::kMaxEpisodeSteps);
  if (!std::isfinite(m.episode_return)) throw std::invalid_argument("episode_return is not finite");
  replay::Episode e{m.o, m.ag, m.g, m.u};
  replay::validate_episode({check.task.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps}, e);
  check_bound("o", m.o, kMaxAbsObservation);
  check_bound("ag", m.ag, kMaxAbsPosition);
  check_bound("g", m.g, kMaxAbsPosition);
  check_bound("u", m.u, check.max_u * (1.0f + 1e-6f));
  if (check.reward) check_return(m, check.reward);
  return e;
}

bool batch_fits(const dds::Batch& b, const BatchShape& shape) {
  const auto n = static_cast<std::size_t>(b.size);
  const auto obs = static_cast<std::size_t>(shape.obs_dim), goal = static_cast<std::size_t>(shape.goal_dim);
  const auto action = static_cast<std::size_t>(shape.action_dim);
  // A kind outside the IDL's fails here: it is neither branch's.
  const bool counts_ok =
      b.kind == dds::BatchKind::kNormalizer
          ? n == std::size_t{b.episodes} * static_cast<std::size_t>(shape.steps_per_episode) &&
                b.successes <= b.episodes
          : b.kind == dds::BatchKind::kTraining && b.episodes == 0 && b.successes == 0 && b.augmented <= b.size;
  const bool size_ok = b.kind == dds::BatchKind::kNormalizer || b.size == static_cast<std::uint32_t>(shape.batch_size);
  return counts_ok && size_ok && n > 0 && b.obs_dim == obs && b.goal_dim == goal && b.action_dim == action &&
         b.o.size() == n * obs && b.g.size() == n * goal && b.u.size() == n * action && b.o2.size() == b.o.size() &&
         b.r.size() == n && util::all_finite(b.o) && util::all_finite(b.g) && util::all_finite(b.u) &&
         util::all_finite(b.o2) && util::all_finite(b.r) && std::isfinite(b.epsilon);
}

}  // namespace tdaher::nodes
