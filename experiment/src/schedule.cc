#include "tdaher/experiment/schedule.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "tdaher/envs/task.h"
#include "tdaher/experiment/batch_source.h"

namespace tdaher::experiment {

std::int64_t budget_env_steps(const config::RunConfig& c) {
  const auto& t = c.train;
  const std::int64_t epoch =
      std::int64_t{t.cycles_per_epoch} * t.n_actors * t.rollouts_per_actor * envs::kMaxEpisodeSteps;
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
  s.samples_per_insert = c.dds.samples_per_insert > 0
                             ? c.dds.samples_per_insert
                             : std::max(1e-3, cycle_samples / static_cast<double>(s.cycle_env_steps));
  s.min_replay_size = c.dds.min_replay_size > 0 ? c.dds.min_replay_size : s.cycle_env_steps;
  // Reverb requires error_buffer >= samples_per_insert; at least one batch must fit too.
  const double derived = 2 * std::max(cycle_samples, static_cast<double>(t.batch_size));
  s.error_buffer = std::max(
      {c.dds.error_buffer > 0 ? c.dds.error_buffer : derived, s.samples_per_insert, static_cast<double>(t.batch_size)});
  s.updates_per_version = std::max(1, t.batches_per_cycle) * per_batch;
  s.versions_per_eval = std::max(1, t.cycles_per_epoch);
  s.eval_every = t.eval_every;
  s.checkpoint_every = std::max(1, t.checkpoint_every);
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
  return s;
}

bool NodeSchedule::round_due(std::uint32_t v) const {
  if (v == 0) return false;
  if (v % static_cast<std::uint32_t>(versions_per_eval) == 0) return true;
  if (eval_every <= 0) return false;
  const std::int64_t steps = std::int64_t{v} * cycle_env_steps;
  return steps / eval_every > (steps - cycle_env_steps) / eval_every;
}

namespace {

__extension__ using int128 = __int128;  // GCC and Clang; __extension__: -Wpedantic

// Sum over i in [0, n) of floor((a i + b) / m), for a, b >= 0 and m > 0, in O(log m) steps (the
// classic floor-sum reduction): rounds_by's count of the epoch ends that also reach an eval mark.
int128 floor_sum(int128 n, int128 m, int128 a, int128 b) {
  int128 sum = 0;
  while (n > 0) {
    sum += (a / m) * n * (n - 1) / 2 + (b / m) * n;
    a %= m;
    b %= m;
    const int128 top = a * n + b;  // the last term's numerator, reduced
    if (top < m) break;
    n = top / m;
    b = top % m;
    std::swap(m, a);
  }
  return sum;
}

}  // namespace

int NodeSchedule::rounds_by(std::uint32_t v) const {
  const std::int64_t per = versions_per_eval, steps = cycle_env_steps;
  if (eval_every <= 0) return static_cast<int>(v / per);
  if (eval_every <= steps) return static_cast<int>(v);  // every cycle reaches a mark
  // Epoch ends, plus cycles that reach a multiple of eval_every (one each, as marks are more than
  // a cycle apart), less the epoch ends that are both: j x per reaches one when
  // (j per steps) mod eval_every < steps. Closed form, not a loop: a version comes from a message.
  const std::int64_t epochs = v / per;
  const std::int64_t marks = std::int64_t{v} * steps / eval_every;
  const std::int64_t a = per * steps;
  const auto both =
      static_cast<std::int64_t>(floor_sum(epochs, eval_every, a, a) - floor_sum(epochs, eval_every, a, a - steps));
  return static_cast<int>(epochs + marks - both);
}

std::uint32_t NodeSchedule::round_version(int round) const {
  const auto per = static_cast<std::uint32_t>(versions_per_eval);
  if (round <= 0) return 0;
  if (eval_every <= 0) return static_cast<std::uint32_t>(round) * per;
  // The first version whose rounds_by reaches `round`: at most round x per (epoch ends alone).
  std::uint64_t lo = 1, hi = std::uint64_t{static_cast<std::uint32_t>(round)} * per;
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    if (rounds_by(static_cast<std::uint32_t>(mid)) >= round)
      hi = mid;
    else
      lo = mid + 1;
  }
  return static_cast<std::uint32_t>(lo);
}

bool NodeSchedule::checkpoint_after(int round) const {
  const std::uint32_t v = round_version(round), per = static_cast<std::uint32_t>(versions_per_eval);
  return v % per == 0 && (v / per) % static_cast<std::uint32_t>(checkpoint_every) == 0;
}

NodeSchedule in_process_schedule(const config::RunConfig& c) {
  NodeSchedule s = derive(c, true);
  s.updates_per_version = c.train.batches_per_cycle * updates_per_batch(c);  // may be 0 in process
  return s;
}

}  // namespace tdaher::experiment
