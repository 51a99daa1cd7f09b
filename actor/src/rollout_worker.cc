#include "tdaher/actor/rollout_worker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "tdaher/util/random.h"
#include "tdaher/learner/relay.h"

namespace tdaher::actor {

RolloutWorker::RolloutWorker(const envs::TaskSpec& task, envs::RewardType reward,
                             const learner::DdpgConfig& policy_config, Exploration exploration, bool relay,
                             std::uint64_t seed)
    : env_(task, reward),
      policy_config_(policy_config),
      exploration_(exploration),
      relay_(relay),
      env_seeds_(seed),
      noise_rng_(seed ^ 0x5deece66dULL),
      obs_(env_.make_observation()) {
  if (exploration_.approach_p > 0 || relay_) {
    const envs::ObsEntry* grip = task.layout.find("grip_pos");
    const envs::ObsEntry* object = task.layout.find("object_pos");
    if (!grip || !object) {
      throw std::invalid_argument(std::string(relay_ ? "her.relay" : "explore.approach_p") +
                                  " needs a task with an object; " + std::string(task.name) + " has none");
    }
    grip_offset_ = grip->offset;
    object_offset_ = object->offset;
  }
  const int goal_input = relay_ ? learner::relay::kInputGoalDim : envs::kGoalDim;
  if (policy_config_.goal_dim != goal_input) {
    throw std::invalid_argument("RolloutWorker: the policy's goal input has " +
                                std::to_string(policy_config_.goal_dim) + " values; " +
                                (relay_ ? "a relay policy" : "this task") + " needs " + std::to_string(goal_input));
  }
}

void RolloutWorker::set_policy(std::span<const float> parameters) {
  if (policy_) {
    policy_->set_parameters(parameters);
  } else {
    policy_.emplace(policy_config_, parameters);
  }
}

// baselines: u = pi + noise_eps * max_u * N(0, 1), clipped; then with probability random_eps
// u is replaced by a uniform action. Both draws happen every step to keep the streams aligned.
// With relay, the policy acts on [0 | g], or on [object | 0] at a relay step (its draw every
// exploring step; none when relay is off, so the stream is the one above).
void RolloutWorker::choose_action(bool explore, const float* o, const float* g, float* u) {
  const int n = envs::kActionDim;
  const float max_u = policy_config_.max_u;
  bool reach = false;
  float relay_goal[learner::relay::kInputGoalDim];
  if (relay_) {
    reach = explore && uniform01(noise_rng_) < exploration_.relay_p && far_from_object(o);
    learner::relay::widen_goals(reach ? learner::relay::Task::kReach : learner::relay::Task::kGoal,
                                reach ? o + object_offset_ : g, 1, relay_goal);
    g = relay_goal;
  }
  if (policy_) {
    policy_->act(o, g, 1, u);
  } else {
    std::fill_n(u, n, 0.0f);
  }
  if (!explore) return;
  for (int i = 0; i < n; ++i) {
    const auto noise = static_cast<float>(exploration_.noise_eps * standard_normal(noise_rng_));
    u[i] = std::clamp(u[i] + noise * max_u, -max_u, max_u);
  }
  const bool random = (uniform01(noise_rng_) < exploration_.random_eps && !reach) || !policy_;
  for (int i = 0; i < n; ++i) {
    const float r = max_u * static_cast<float>(uniform(noise_rng_, -1.0, 1.0));
    if (random) u[i] = r;
  }
  if (exploration_.approach_p > 0) approach_object(o, u);
}

// The approach step: the gripper's displacement command toward the object, scaled as a whole to
// at most max_u (the direction kept), plus noise; the finger command stays as chosen. Its draws
// happen every exploring step, so the stream does not depend on the state.
void RolloutWorker::approach_object(const float* o, float* u) {
  const bool approach = uniform01(noise_rng_) < exploration_.approach_p;
  std::array<double, 3> noise{}, d{};
  for (double& x : noise) x = exploration_.noise_eps * standard_normal(noise_rng_);
  if (!approach || !far_from_object(o)) return;
  double peak = 1;
  for (int i = 0; i < 3; ++i) {
    d[i] = static_cast<double>(o[object_offset_ + i]) - o[grip_offset_ + i];
    peak = std::max(peak, std::abs(d[i]) / envs::kActionScale);
  }
  const double max_u = policy_config_.max_u;
  for (int i = 0; i < 3; ++i) {
    u[i] = static_cast<float>(std::clamp(max_u * (d[i] / envs::kActionScale / peak + noise[i]), -max_u, max_u));
  }
}

bool RolloutWorker::far_from_object(const float* o) const {
  double dist2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = static_cast<double>(o[object_offset_ + i]) - o[grip_offset_ + i];
    dist2 += d * d;
  }
  return dist2 > kApproachRadius * kApproachRadius;
}

EpisodeResult RolloutWorker::run_episode(bool explore, const StepObserver& observe) {
  const envs::TaskSpec& task = env_.spec();
  const int T = envs::kMaxEpisodeSteps, od = task.obs_dim(), gd = envs::kGoalDim, ad = envs::kActionDim;
  EpisodeResult result;
  replay::Episode& ep = result.episode;
  ep.o.resize(static_cast<std::size_t>((T + 1) * od));
  ep.ag.resize(static_cast<std::size_t>((T + 1) * gd));
  ep.g.resize(static_cast<std::size_t>(T * gd));
  ep.u.resize(static_cast<std::size_t>(T * ad));

  env_.reset(env_seeds_(), &obs_);
  if (observe) observe(0, env_, obs_, false);
  std::array<double, envs::kActionDim> action{};
  for (int t = 0; t <= T; ++t) {
    float* o = &ep.o[static_cast<std::size_t>(t * od)];
    std::transform(obs_.observation.begin(), obs_.observation.end(), o, [](double x) { return static_cast<float>(x); });
    std::transform(obs_.achieved_goal.begin(), obs_.achieved_goal.end(), &ep.ag[static_cast<std::size_t>(t * gd)],
                   [](double x) { return static_cast<float>(x); });
    if (t == T) break;
    float* g = &ep.g[static_cast<std::size_t>(t * gd)];
    std::transform(obs_.desired_goal.begin(), obs_.desired_goal.end(), g,
                   [](double x) { return static_cast<float>(x); });
    float* u = &ep.u[static_cast<std::size_t>(t * ad)];
    choose_action(explore, o, g, u);
    std::copy_n(u, ad, action.begin());
    const envs::StepResult r = env_.step(action, &obs_);
    result.episode_return += r.reward;
    result.success = r.is_success;
    ++env_steps_;
    if (observe) observe(t + 1, env_, obs_, r.is_success);
  }
  return result;
}

std::string RolloutWorker::save_streams() const {
  std::ostringstream out;
  out << env_seeds_ << ' ' << noise_rng_ << ' ' << env_steps_;
  return out.str();
}

void RolloutWorker::load_streams(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 env_seeds, noise;
  std::int64_t steps = -1;
  in >> env_seeds >> noise >> steps;
  if (in.fail() || steps < 0 || !(in >> std::ws).eof()) {
    throw std::runtime_error("RolloutWorker::load_streams: not a rollout worker's random streams");
  }
  env_seeds_ = env_seeds;
  noise_rng_ = noise;
  env_steps_ = steps;
}

}  // namespace tdaher::actor
