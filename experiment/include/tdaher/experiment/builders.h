// The one way each part of a run is built from its config: the task, the reward, the HER sampler,
// the augmenter and its participation schedule, the learner's config and the rollout workers, and
// the run's random streams they draw from. The in-process trainer and the distributed nodes both
// build here, which is what lets a lockstep run over DDS reproduce the in-process progress.csv.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/augment/augmenter.h"
#include "tdaher/augment/participation.h"
#include "tdaher/config/config.h"
#include "tdaher/envs/reward.h"
#include "tdaher/envs/task.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::experiment {

// The run's random streams: seed s of stream k is stream_seed(s, k) (splitmix64). Rollout worker
// i draws from stream kWorkerStreams + i. The distributed lockstep schedule uses the same streams
// in the same processes' roles, which is what makes it reproduce the in-process progress.csv.
inline constexpr std::uint64_t kWorkerStreams = 0;
inline constexpr std::uint64_t kSamplerStream = 1000000;
inline constexpr std::uint64_t kEvalStream = 2000000;
inline constexpr std::uint64_t kAugmentStream = 3000000;
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream);

// The task named `name`; throws std::invalid_argument listing the tasks when there is none.
const envs::TaskSpec& require_task(const std::string& name);

// config.reward: "dense" or sparse.
envs::RewardType reward_type(const config::RunConfig& config);
// The task's compute_reward as the HER sampler's and the augmenter's reward (`task` must outlive it).
replay::RewardFn reward_fn(const envs::TaskSpec& task, envs::RewardType type);

// The HER sampler a config asks for (strategy, k, futureactual, GER jitter; the task's reward).
replay::HerSampler make_her_sampler(const config::RunConfig& config);

// The augmenter and schedule a config asks for (make_augmenter: nullptr when tda.enabled is false).
std::unique_ptr<augment::Augmenter> make_augmenter(const config::RunConfig& config);
std::unique_ptr<augment::ParticipationSchedule> make_schedule(const config::TdaParams& tda);

// her.relay: where the gripper position is in the task's observation (the reach sub-task's
// achieved goal). Throws std::invalid_argument when the task has no object to reach for.
int relay_grip_offset(const config::RunConfig& config);

// A thread count from the config: `configured` when positive, else the cores this process may
// run on (its CPU affinity mask).
int resolve_threads(int configured);

// The learner's sizes and hyperparameters for a run config (with her.relay, a 6-wide goal input;
// ddpg.threads resolved).
learner::DdpgConfig ddpg_config(const config::RunConfig& config);

// A rollout worker of the config's task, reward, policy sizes and exploration, seeded with `seed`.
std::unique_ptr<actor::RolloutWorker> make_worker(const config::RunConfig& config, std::uint64_t seed);

}  // namespace tdaher::experiment
