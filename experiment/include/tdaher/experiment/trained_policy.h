// A run's trained policy as `tdaher eval` acts with it, for callers outside a rollout worker: the
// Python module's load_policy and `tdaher export --onnx`. Deterministic: the actor net on the
// clipped, normalised observation and goal, times max_u; with her.relay the goal goes into the
// task half of the relay's [reach goal | task goal] input, as a test episode puts it.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tdaher/config/config.h"
#include "tdaher/learner/ddpg_config.h"
#include "tdaher/learner/policy.h"

namespace tdaher::experiment {

class TrainedPolicy {
 public:
  // From a run dir (DIR/config.yaml and DIR/checkpoints/learner.bin) or a learner checkpoint file
  // of one (DIR/checkpoints/learner.bin or learner.bin.prev: its config is DIR/config.yaml).
  // Throws std::runtime_error naming what is missing or broken.
  explicit TrainedPolicy(const std::string& run_dir_or_checkpoint);

  const config::RunConfig& config() const { return config_; }
  const std::string& run_dir() const { return run_dir_; }
  const std::string& checkpoint() const { return checkpoint_; }
  // The net's sizes and input clipping (goal_dim is 6 with the relay).
  const learner::DdpgConfig& net() const { return net_; }
  bool relay() const { return relay_; }
  // learner::Policy's vector: [actor parameters | obs mean | obs stddev | goal mean | goal stddev].
  std::span<const float> parameters() const { return parameters_; }
  // The policy act() runs (its actor net and normalisation, for exporters).
  const learner::Policy& policy() const { return *policy_; }
  int obs_dim() const { return net_.obs_dim; }
  int action_dim() const { return net_.action_dim; }

  // u (n x action_dim, row-major) for n row-major rows of o (n x obs_dim) and task goals g (n x 3):
  // each row's action bit for bit as a test episode of `tdaher eval` computes it.
  void act(const float* o, const float* g, int n, float* u);

 private:
  config::RunConfig config_;
  std::string run_dir_, checkpoint_;
  learner::DdpgConfig net_;
  bool relay_ = false;
  std::vector<float> parameters_;
  std::optional<learner::Policy> policy_;
  std::vector<float> wide_goals_;  // relay: n x 6
};

}  // namespace tdaher::experiment
