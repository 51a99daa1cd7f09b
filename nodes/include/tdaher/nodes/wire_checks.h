// What a node checks of a received message before it uses it, and what it counts of those it
// refuses; the conversions from the wire's messages to the algorithm's structs.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "tdaher/dds/dds.h"
#include "tdaher/envs/reward.h"
#include "tdaher/envs/task.h"
#include "tdaher/experiment/eval_rounds.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::nodes {

// Messages a node refused, by reason (NodeStatus.dropped_*); `unsent` counts its own writes that
// DDS refused. `dropped` in NodeStatus is total().
struct Drops {
  std::atomic<std::int64_t> foreign{0};     // another run instance, or another run's name
  std::atomic<std::int64_t> invalid{0};     // malformed, non-finite or implausible
  std::atomic<std::int64_t> unexpected{0};  // well-formed, but not from this run's state
  std::atomic<std::int64_t> unsent{0};
  std::int64_t total() const { return foreign + invalid + unexpected + unsent; }
  void fill(dds::NodeStatus& status) const;
  // "N dropped (F of another run instance, I invalid, U unexpected, W unsent)", for a node's last line.
  std::string text() const;
};

// What an honest actor's episode cannot fail, beyond shapes and finite values: the bounds of
// the Fetch world (no coordinate beyond kMaxAbsPosition metres, no observation beyond
// kMaxAbsObservation, actions within max_u) and a return that the rewards recomputed from its
// achieved and desired goals confirm (within kReturnTolerance: float rounding at the threshold).
inline constexpr float kMaxAbsPosition = 10.0f;
inline constexpr float kMaxAbsObservation = 1000.0f;
inline constexpr double kReturnTolerance = 2.0;
struct EpisodeCheck {
  const envs::TaskSpec& task;
  float max_u = 1.0f;
  replay::RewardFn reward;  // the run's (experiment::reward_fn)
};

// Checks a received Episode against the run and task (run name, dims, steps, sizes, finite and
// plausible values) and converts it. Throws std::invalid_argument saying what is wrong.
replay::Episode to_replay_episode(const dds::Episode& message, const std::string& run, const EpisodeCheck& check);

// What a received Batch must match: the run's dims, its training batch size and episode length.
struct BatchShape {
  int obs_dim = 0, goal_dim = 0, action_dim = 0;
  int batch_size = 0;         // train.batch_size: every training batch
  int steps_per_episode = 0;  // T: a normaliser batch holds episodes x T transitions
};
// Shapes match, a normaliser batch holds whole episodes (its count is the run's env steps) and
// no more successes than episodes, a training batch has exactly batch_size rows, and every value
// is finite (a NaN would spread through every weight).
bool batch_fits(const dds::Batch& batch, const BatchShape& shape);

// An EvalResult as experiment::EvalRounds counts it (its run and run id checked by the caller).
inline experiment::RoundResult round_result(const dds::EvalResult& r) {
  return {r.actor_id, r.policy_version, r.episodes, r.success_rate, r.mean_return};
}

}  // namespace tdaher::nodes
