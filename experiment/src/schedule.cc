#include "tdaher/experiment/schedule.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "tdaher/envs/task.h"
#include "tdaher/experiment/batch_source.h"

namespace tdaher::experiment {

std::int64_t budget_env_steps(const config::RunConfig& c) {
  const auto& t = c.train;
  const std::int64_t epoch = std::int64_t{t.cycles_per_epoch} * t.n_actors * t.rollouts_per_actor * envs::kMaxEpisodeSteps;
  return t.max_env_steps > 0 ? std::min(epoch * t.epochs, t.max_env_steps) : epoch * t.epochs;
}

namespace {

NodeSchedule derive(const config::RunConfig& c, bool lockstep) {
  NodeSchedule s;
  const auto& t = c.train;
  s.lockstep = lockstep;
  s.actors = t.n_actors;
  s.rollouts_per_actor = t.rollouts_per_actor;
  s.steps_per_episode = envs::kMaxEpisodeSteps;
  s.cycle_env_steps = static_cast<std::int64_t>(t.n_actors) * t.rollouts_per_actor * s.steps_per_episode;
  s.epoch_env_steps = s.cycle_env_steps * t.cycles_per_epoch;
  s.budget_env_steps = budget_env_steps(c);  // the in-process trainer's
  // her.relay: a reach batch after each task batch, so twice the batches and updates.
  const int per_batch = updates_per_batch(c);
  const double cycle_samples = static_cast<double>(t.batches_per_cycle) * per_batch * t.batch_size;
  s.samples_per_insert = c.dds.samples_per_insert > 0 ? c.dds.samples_per_insert
                                                      : std::max(1e-3, cycle_samples / static_cast<double>(s.cycle_env_steps));
  s.min_replay_size = c.dds.min_replay_size > 0 ? c.dds.min_replay_size : s.cycle_env_steps;
  // Reverb requires error_buffer >= samples_per_insert; at least one batch must fit too.
  const double derived = 2 * std::max(cycle_samples, static_cast<double>(t.batch_size));
  s.error_buffer = std::max({c.dds.error_buffer > 0 ? c.dds.error_buffer : derived, s.samples_per_insert,
                             static_cast<double>(t.batch_size)});
  s.updates_per_version = std::max(1, t.batches_per_cycle) * per_batch;
  s.versions_per_eval = std::max(1, t.cycles_per_epoch);
  return s;
}

}  // namespace

NodeSchedule node_schedule(const config::RunConfig& c) {
  const NodeSchedule s = derive(c, c.dds.schedule == "lockstep");
  const auto& t = c.train;
  // Lockstep publishes v+1 when the cycle's batches were used; with none it would never move on.
  if (s.lockstep && t.batches_per_cycle < 1) {
    throw std::invalid_argument("dds.schedule lockstep needs train.batches_per_cycle >= 1");
  }
  // The nodes' eval rounds are whole epochs (round = policy version / cycles_per_epoch).
  if (t.eval_every > 0 && t.eval_every != s.epoch_env_steps) {
    throw std::invalid_argument("train.eval_every " + std::to_string(t.eval_every) +
                                " is for --inproc runs: the distributed schedule tests once per epoch (" +
                                std::to_string(s.epoch_env_steps) + " env steps); fewer cycles_per_epoch test more often");
  }
  return s;
}

NodeSchedule in_process_schedule(const config::RunConfig& c) {
  NodeSchedule s = derive(c, true);
  s.updates_per_version = c.train.batches_per_cycle * updates_per_batch(c);  // may be 0 in process
  return s;
}

}  // namespace tdaher::experiment
