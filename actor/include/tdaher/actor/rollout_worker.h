// A rollout worker: one Fetch env and the latest policy; collects whole episodes with the
// baselines exploration (her/ddpg.py _random_action / get_actions) or deterministically for tests.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <span>

#include "tdaher/envs/fetch_env.h"
#include "tdaher/learner/policy.h"
#include "tdaher/actor/exploration.h"
#include "tdaher/replay/episode_store.h"

namespace tdaher::actor {

inline constexpr double kApproachRadius = 0.03;  // m, RHER's

struct EpisodeResult {
  replay::Episode episode;
  bool success = false;  // is_success at the last step
  double episode_return = 0;
};

// Sees an episode as it runs: called after the reset (t = 0, is_success false) and after each step
// t = 1..T, with the env and the observation the policy acts on next (the render command draws it).
using StepObserver =
    std::function<void(int t, const envs::FetchEnv& env, const envs::Observation& obs, bool is_success)>;

class RolloutWorker {
 public:
  // `seed` drives both the env's resets and the exploration noise of this worker. `relay`: a
  // relay policy (her.relay: the goal input is [reach goal | task goal]; needs an object).
  RolloutWorker(const envs::TaskSpec& task, envs::RewardType reward, const learner::DdpgConfig& policy_config,
                Exploration exploration, bool relay, std::uint64_t seed);

  // Replaces the policy with a newer broadcast (Ddpg::policy_parameters()).
  void set_policy(std::span<const float> parameters);
  bool has_policy() const { return policy_.has_value(); }

  // One full episode (T steps). Explores when `explore`; acts deterministically otherwise.
  // Without a policy yet, exploring actions are uniform random. `observe`, if set, sees every state.
  EpisodeResult run_episode(bool explore, const StepObserver& observe = {});

  const envs::FetchEnv& env() const { return env_; }
  std::int64_t env_steps() const { return env_steps_; }

  // Where this worker's random streams (env resets, exploration) and step count are, as text, so
  // a resumed run goes on with the episodes it would have run. load_streams throws
  // std::runtime_error on text that is not such a state, and then leaves the worker as it was.
  std::string save_streams() const;
  void load_streams(const std::string& state);

 private:
  void choose_action(bool explore, const float* o, const float* g, float* u);
  void approach_object(const float* o, float* u);
  bool far_from_object(const float* o) const;

  envs::FetchEnv env_;
  learner::DdpgConfig policy_config_;
  Exploration exploration_;
  bool relay_ = false;
  std::optional<learner::Policy> policy_;
  std::mt19937_64 env_seeds_, noise_rng_;
  envs::Observation obs_;
  std::int64_t env_steps_ = 0;
  int grip_offset_ = -1, object_offset_ = -1;  // in the observation, for approach_p and relay
};

}  // namespace tdaher::actor
