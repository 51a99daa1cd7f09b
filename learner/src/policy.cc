#include "tdaher/learner/policy.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "actor_io.h"

namespace tdaher::learner {

Policy::Policy(const DdpgConfig& config, std::span<const float> parameters)
    : config_(config), actor_((validate(config), detail::make_actor(config, 0))) {
  set_parameters(parameters);
}

int Policy::num_parameters(const DdpgConfig& config) {
  return static_cast<int>(detail::actor_parameter_count(config)) + 2 * (config.obs_dim + config.goal_dim);
}

namespace {

// policy_parameters_problem for a policy whose flat vector has `expected` values.
std::string parameters_problem(const DdpgConfig& config, std::size_t expected, std::span<const float> parameters) {
  if (parameters.size() != expected) {
    return "got " + std::to_string(parameters.size()) + " parameters, this config needs " + std::to_string(expected);
  }
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (!std::isfinite(parameters[i])) return "parameter " + std::to_string(i) + " is not finite";
  }
  // The tail: obs mean, obs stddev, goal mean, goal stddev.
  const auto obs = static_cast<std::size_t>(config.obs_dim), goal = static_cast<std::size_t>(config.goal_dim);
  const std::size_t tail = expected - 2 * (obs + goal);
  for (std::size_t i = 0; i < tail; ++i) {
    if (std::abs(parameters[i]) > kMaxPolicyWeight) {
      return "actor parameter " + std::to_string(i) + " is " + std::to_string(parameters[i]) + ", beyond +-" +
             std::to_string(static_cast<int>(kMaxPolicyWeight)) + " (a diverged or forged policy)";
    }
  }
  const auto positive = [&](std::size_t from, std::size_t n) {
    for (std::size_t i = from; i < from + n; ++i) {
      if (!(parameters[i] > 0.0f)) return "normaliser stddev (parameter " + std::to_string(i) + ") is not positive";
    }
    return std::string();
  };
  if (std::string p = positive(tail + obs, obs); !p.empty()) return p;
  return positive(tail + 2 * obs + goal, goal);
}

}  // namespace

std::string policy_parameters_problem(const DdpgConfig& config, std::span<const float> parameters) {
  return parameters_problem(config, static_cast<std::size_t>(Policy::num_parameters(config)), parameters);
}

void Policy::set_parameters(std::span<const float> parameters) {
  const auto actor_size = static_cast<std::size_t>(actor_.num_parameters());
  const std::size_t expected = actor_size + 2 * static_cast<std::size_t>(config_.obs_dim + config_.goal_dim);
  if (const std::string problem = parameters_problem(config_, expected, parameters); !problem.empty()) {
    throw std::invalid_argument("Policy: " + problem);
  }
  actor_.set_parameters(parameters.first(actor_size));
  normalization_.assign(parameters.begin() + static_cast<std::ptrdiff_t>(actor_size), parameters.end());
}

void Policy::act(const float* o, const float* g, int n, float* u) {
  inputs_.resize(config_.obs_dim + config_.goal_dim, n);
  detail::write_actor_input(config_, detail::unpack_normalization(config_, normalization_), o, g, n, inputs_);
  detail::write_actions(actor_.forward(inputs_), config_.max_u, u);
}

}  // namespace tdaher::learner
