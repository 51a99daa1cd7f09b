// The deterministic policy that actors run between broadcasts, rebuilt from the flat vector
// Ddpg::policy_parameters() returns:
//   [actor parameters | obs mean | obs stddev | goal mean | goal stddev]
// It acts bit for bit as Ddpg::act did when the vector was taken.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/ddpg_config.h"
#include "tdaher/learner/mlp.h"

namespace tdaher::learner {

class Policy {
 public:
  // Throws std::invalid_argument if the config does not validate() or the vector's size is not
  // num_parameters(config).
  Policy(const DdpgConfig& config, std::span<const float> parameters);

  static int num_parameters(const DdpgConfig& config);
  // Takes a newer broadcast of the same config; same checks as the constructor.
  void set_parameters(std::span<const float> parameters);
  // u (n x action_dim, row-major) = pi(o, g) for n rows of o and g.
  void act(const float* o, const float* g, int n, float* u);

 private:
  DdpgConfig config_;
  Mlp actor_;
  std::vector<float> normalization_;  // the vector's tail: obs mean, stddev, goal mean, stddev
  Eigen::MatrixXf inputs_;
};

}  // namespace tdaher::learner
