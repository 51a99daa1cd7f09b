// The numbers a run's schedule runs on, all derived from its config: the env-step budget where
// both the in-process trainer and the distributed run stop, and the distributed schedule's cadence
// (cycle and epoch sizes, updates per weights version, versions per eval round, the async rate
// limiter's parameters). docs/distributed.md describes the two distributed schedules (async,
// lockstep) that run on them.
#pragma once

#include <cstdint>

#include "tdaher/config/config.h"

namespace tdaher::experiment {

// Updates in a row that may be skipped (a non-finite loss or gradient) or, in the learner node,
// batches dropped as malformed, before the learner stops the run instead of waiting on data that
// does not come good (both schedules).
inline constexpr int kMaxBadUpdatesInARow = 100;

// Where a run ends, in training env steps: train.epochs epochs of cycles_per_epoch x n_actors x
// rollouts_per_actor episodes, capped by train.max_env_steps (both schedules stop there).
std::int64_t budget_env_steps(const config::RunConfig& config);

// The numbers the distributed schedule runs on.
struct NodeSchedule {
  bool lockstep = false;  // dds.schedule
  // train.n_actors. Lockstep: the workers, ids 0 .. actors - 1. Async: the actors (ids below it)
  // that run the test rounds, so that a round has the config's episodes however many actors run.
  int actors = 1;
  int rollouts_per_actor = 1;  // lockstep: episodes per worker per version
  int steps_per_episode = 50;
  std::int64_t cycle_env_steps = 0;   // train.n_actors x rollouts_per_actor x T
  std::int64_t epoch_env_steps = 0;   // cycles_per_epoch x cycle_env_steps
  std::int64_t budget_env_steps = 0;  // epochs x epoch_env_steps, capped by max_env_steps
  double samples_per_insert = 0;      // async: the rate limiter
  std::int64_t min_replay_size = 0;
  double error_buffer = 0;
  int updates_per_version = 1;  // batches_per_cycle (>= 1), twice that with her.relay
  int versions_per_eval = 1;    // cycles_per_epoch: versions per epoch
  std::int64_t eval_every = 0;  // train.eval_every: env steps between test rounds (0: epochs)
  int checkpoint_every = 1;     // train.checkpoint_every, in epochs

  // The run clock both drivers keep (the in-process trainer, and the nodes by weights versions):
  // version v is the policy after v cycles of cycle_env_steps, and a test round (a progress row)
  // is due after cycle v when v ends an epoch or is the first cycle to reach a multiple of
  // eval_every env steps. Rounds are numbered 1, 2, ... in version order.
  bool round_due(std::uint32_t version) const;
  // The rounds due at versions 1..v: the round that version v is in (its statistics' row key).
  int rounds_by(std::uint32_t version) const;
  // The version round k (>= 1) is tested with.
  std::uint32_t round_version(int round) const;
  // The first version at or after v (>= 1) that a round is due at.
  std::uint32_t next_round_version(std::uint32_t version) const {
    return round_version(version == 0 ? 1 : rounds_by(version - 1) + 1);
  }
  // progress.csv's epoch of round k: the epoch its cycle is in (an epoch's rows share its number).
  int round_epoch(int round) const { return static_cast<int>((round_version(round) - 1) / versions_per_eval); }
  // Whether round k's row is followed by a checkpoint: it ends an epoch, and every checkpoint_every-th.
  bool checkpoint_after(int round) const;
};
// Throws std::invalid_argument for a config the schedule cannot run (lockstep without updates).
NodeSchedule node_schedule(const config::RunConfig& config);
// The in-process trainer's: lockstep, whatever dds.schedule says, with any train.eval_every and
// train.batches_per_cycle (0: a cycle without updates).
NodeSchedule in_process_schedule(const config::RunConfig& config);

}  // namespace tdaher::experiment
