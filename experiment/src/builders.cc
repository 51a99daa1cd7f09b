#include "tdaher/experiment/builders.h"

#include <sched.h>

#include <algorithm>
#include <span>
#include <stdexcept>
#include <thread>

#include "tdaher/learner/relay.h"

namespace tdaher::experiment {

// Distinct, well-mixed seeds for the streams of one run (splitmix64 of seed and stream).
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ULL + stream + 1;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

const envs::TaskSpec& require_task(const std::string& name) {
  const envs::TaskSpec* t = envs::find_task(name);
  if (!t) throw std::invalid_argument("unknown task '" + name + "'; choose one of " + envs::task_names());
  return *t;
}

envs::RewardType reward_type(const config::RunConfig& c) {
  return c.reward == "dense" ? envs::RewardType::kDense : envs::RewardType::kSparse;
}

replay::RewardFn reward_fn(const envs::TaskSpec& task, envs::RewardType type) {
  return [&task, type](std::span<const float> ag, std::span<const float> g, std::span<float> r) {
    envs::compute_reward(ag, g, r, type, static_cast<float>(task.distance_threshold));
  };
}

replay::HerSampler make_her_sampler(const config::RunConfig& c) {
  replay::HerOptions o;
  o.replay_k = c.her.strategy == "none" ? 0 : c.her.replay_k;
  o.actual_goals = c.her.strategy == "futureactual";
  o.goal_jitter = c.her.goal_jitter;
  o.goal_jitter_p = c.her.goal_jitter_p;
  return replay::HerSampler(o, reward_fn(require_task(c.task), reward_type(c)));
}

std::unique_ptr<augment::Augmenter> make_augmenter(const config::RunConfig& c) {
  if (!c.tda.enabled) return nullptr;
  const envs::TaskSpec& task = require_task(c.task);
  return std::make_unique<augment::Augmenter>(task.layout, c.tda.ranges, c.tda.copies, reward_fn(task, reward_type(c)));
}

std::unique_ptr<augment::ParticipationSchedule> make_schedule(const config::TdaParams& t) {
  if (t.schedule == "constant") return std::make_unique<augment::ConstantSchedule>(t.epsilon);
  if (t.schedule == "exponential") return std::make_unique<augment::ExponentialSchedule>(t.epsilon, t.decay);
  return std::make_unique<augment::RewardBasedSchedule>(t.r_target, t.r_threshold, t.n_steps);
}

int relay_grip_offset(const config::RunConfig& c) {
  const envs::ObsLayout& layout = require_task(c.task).layout;
  const envs::ObsEntry* grip = layout.find("grip_pos");
  if (!grip || !layout.find("object_pos")) {
    throw std::invalid_argument("her.relay needs a task with an object; " + c.task + " has none");
  }
  return grip->offset;
}

int resolve_threads(int configured) {
  if (configured > 0) return configured;
  cpu_set_t cores;
  if (sched_getaffinity(0, sizeof cores, &cores) == 0) return std::max(1, CPU_COUNT(&cores));
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

learner::DdpgConfig ddpg_config(const config::RunConfig& c) {
  const envs::TaskSpec& task = require_task(c.task);
  learner::DdpgConfig d;
  d.obs_dim = task.obs_dim();
  if (c.her.relay) relay_grip_offset(c);  // refuses a task without an object
  d.goal_dim = c.her.relay ? learner::relay::kInputGoalDim : envs::kGoalDim;
  d.action_dim = envs::kActionDim;
  static_cast<learner::DdpgHyperparams&>(d) = c.ddpg;  // the run's hyperparameters, as they are
  // 0 in the run config is baselines' once per cycle: after every batches_per_cycle-th step (the
  // learner node's steps per weights version, at least 1).
  d.target_update_every =
      c.ddpg.target_update_every > 0 ? c.ddpg.target_update_every : std::max(1, c.train.batches_per_cycle);
  d.seed = c.seed;
  d.threads = resolve_threads(c.ddpg.threads);
  d.precision = learner::precision_from_name(c.ddpg.precision);
  return d;
}

std::unique_ptr<actor::RolloutWorker> make_worker(const config::RunConfig& c, std::uint64_t seed) {
  return std::make_unique<actor::RolloutWorker>(require_task(c.task), reward_type(c), ddpg_config(c), c.explore,
                                                c.her.relay, seed);
}

}  // namespace tdaher::experiment
