#include "tdaher/learner/policy.h"

#include <stdexcept>
#include <string>

#include "actor_io.h"

namespace tdaher::learner {

Policy::Policy(const DdpgConfig& config, std::span<const float> parameters)
    : config_(config), actor_((validate(config), detail::make_actor(config, 0))) {
  set_parameters(parameters);
}

int Policy::num_parameters(const DdpgConfig& config) {
  return detail::make_actor(config, 0).num_parameters() + 2 * (config.obs_dim + config.goal_dim);
}

void Policy::set_parameters(std::span<const float> parameters) {
  const auto actor_size = static_cast<std::size_t>(actor_.num_parameters());
  const std::size_t expected =
      actor_size + 2 * static_cast<std::size_t>(config_.obs_dim + config_.goal_dim);
  if (parameters.size() != expected) {
    throw std::invalid_argument("Policy: got " + std::to_string(parameters.size()) +
                                " parameters, this config needs " + std::to_string(expected));
  }
  actor_.set_parameters(parameters.first(actor_size));
  normalization_.assign(parameters.begin() + static_cast<std::ptrdiff_t>(actor_size),
                        parameters.end());
}

void Policy::act(const float* o, const float* g, int n, float* u) {
  inputs_.resize(config_.obs_dim + config_.goal_dim, n);
  detail::write_actor_input(config_, detail::unpack_normalization(config_, normalization_), o, g, n,
                            inputs_);
  detail::write_actions(actor_.forward(inputs_), config_.max_u, u);
}

}  // namespace tdaher::learner
