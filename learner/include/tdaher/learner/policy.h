// The deterministic policy that actors run between broadcasts, rebuilt from the flat vector
// Ddpg::policy_parameters() returns:
//   [actor parameters | obs mean | obs stddev | goal mean | goal stddev]
// It acts bit for bit as Ddpg::act did when the vector was taken.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/ddpg_config.h"
#include "tdaher/learner/mlp.h"

namespace tdaher::learner {

// Bound on the magnitude of every actor weight, bias and gain a policy may carry. Trained actors'
// are O(1); finite values far beyond it (a forged broadcast, a diverged learner) overflow float in
// the forward pass and give NaN actions. With inputs clipped to +-norm_clip it keeps the default
// nets' (3 x 256) activations below 1e26.
inline constexpr float kMaxPolicyWeight = 1e4f;

// What makes `parameters` unusable as a policy of `config`, or "" when nothing does: a size other
// than Policy::num_parameters(config), a value that is not finite (NaN, +-Inf), an actor parameter
// beyond +-kMaxPolicyWeight, or a normaliser stddev that is not positive (the learner's are at
// least norm_eps; 0 would divide by zero).
std::string policy_parameters_problem(const DdpgConfig& config, std::span<const float> parameters);

class Policy {
 public:
  // Throws std::invalid_argument (with policy_parameters_problem's reason) if the config does not
  // validate() or the parameters are unusable; the policy is then left as it was.
  Policy(const DdpgConfig& config, std::span<const float> parameters);

  static int num_parameters(const DdpgConfig& config);
  // Takes a newer broadcast of the same config; same checks as the constructor.
  void set_parameters(std::span<const float> parameters);
  // u (n x action_dim, row-major) = pi(o, g) for n rows of o and g.
  void act(const float* o, const float* g, int n, float* u);

  // What act() computes with, for exporters: the actor net (its tanh output times max_u is pi)
  // and the input normalisation, the vector's tail: obs mean, obs stddev, goal mean, goal stddev.
  const DdpgConfig& config() const { return config_; }
  const Mlp& actor() const { return actor_; }
  std::span<const float> normalization() const { return normalization_; }

 private:
  DdpgConfig config_;
  Mlp actor_;
  std::vector<float> normalization_;  // the vector's tail: obs mean, stddev, goal mean, stddev
  Eigen::MatrixXf inputs_;
};

}  // namespace tdaher::learner
