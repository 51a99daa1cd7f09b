// What Ddpg and Policy share on the acting path, so that both act bit for bit alike.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/ddpg_config.h"
#include "tdaher/learner/mlp.h"
#include "tdaher/learner/normalizer.h"

namespace tdaher::learner::detail {

// The hidden-layer norm of the actor and the critic.
inline HiddenNorm hidden_norm(const DdpgConfig& config) {
  return config.layer_norm ? HiddenNorm::kLayerNorm : HiddenNorm::kNone;
}

// obs_dim + goal_dim -> layers x hidden ReLU -> action_dim tanh; times max_u it is pi.
Mlp make_actor(const DdpgConfig& config, std::uint64_t seed);
// make_actor(config, ...).num_parameters(), without building the net.
std::size_t actor_parameter_count(const DdpgConfig& config);

struct InputNormalization {
  std::span<const float> obs_mean, obs_stddev, goal_mean, goal_stddev;
};

// The tail of the policy vector: obs mean, obs stddev, goal mean, goal stddev.
std::vector<float> pack_normalization(const Normalizer& obs, const Normalizer& goal);
InputNormalization unpack_normalization(const DdpgConfig& config, std::span<const float> packed);

// Rows [o_norm; g_norm] of `out` (at least obs_dim + goal_dim rows, n columns) from n row-major
// rows of o and g: clipped to ±clip_obs, then normalised and clipped to ±norm_clip.
void write_actor_input(const DdpgConfig& config, const InputNormalization& normalization, const float* o,
                       const float* g, int n, Eigen::Ref<Eigen::MatrixXf> out);

// u (n x action_dim, row-major) = max_u * the actor's tanh output (action_dim x n).
void write_actions(const Eigen::MatrixXf& actor_output, float max_u, float* u);

}  // namespace tdaher::learner::detail
