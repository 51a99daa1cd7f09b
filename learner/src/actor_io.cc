#include "actor_io.h"

namespace tdaher::learner::detail {

Mlp make_actor(const DdpgConfig& config, std::uint64_t seed) {
  return Mlp(config.obs_dim + config.goal_dim, std::vector<int>(static_cast<std::size_t>(config.layers), config.hidden),
             config.action_dim, OutputActivation::kTanh, seed, hidden_norm(config));
}

std::size_t actor_parameter_count(const DdpgConfig& config) {
  return Mlp::parameter_count(config.obs_dim + config.goal_dim,
                              std::vector<int>(static_cast<std::size_t>(config.layers), config.hidden),
                              config.action_dim, hidden_norm(config));
}

std::vector<float> pack_normalization(const Normalizer& obs, const Normalizer& goal) {
  std::vector<float> packed;
  packed.reserve(2 * static_cast<std::size_t>(obs.dim() + goal.dim()));
  for (std::span<const float> part : {obs.mean(), obs.stddev(), goal.mean(), goal.stddev()}) {
    packed.insert(packed.end(), part.begin(), part.end());
  }
  return packed;
}

InputNormalization unpack_normalization(const DdpgConfig& config, std::span<const float> packed) {
  const auto obs = static_cast<std::size_t>(config.obs_dim);
  const auto goal = static_cast<std::size_t>(config.goal_dim);
  return {packed.subspan(0, obs), packed.subspan(obs, obs), packed.subspan(2 * obs, goal),
          packed.subspan(2 * obs + goal, goal)};
}

void write_actor_input(const DdpgConfig& config, const InputNormalization& normalization, const float* o,
                       const float* g, int n, Eigen::Ref<Eigen::MatrixXf> out) {
  const float clip = config.clip_obs;
  auto obs = out.topRows(config.obs_dim);
  auto goal = out.middleRows(config.obs_dim, config.goal_dim);
  obs = Eigen::Map<const Eigen::MatrixXf>(o, config.obs_dim, n).cwiseMax(-clip).cwiseMin(clip);
  goal = Eigen::Map<const Eigen::MatrixXf>(g, config.goal_dim, n).cwiseMax(-clip).cwiseMin(clip);
  normalize_columns(obs, normalization.obs_mean, normalization.obs_stddev, config.norm_clip);
  normalize_columns(goal, normalization.goal_mean, normalization.goal_stddev, config.norm_clip);
}

void write_actions(const Eigen::MatrixXf& actor_output, float max_u, float* u) {
  Eigen::Map<Eigen::MatrixXf>(u, actor_output.rows(), actor_output.cols()) = max_u * actor_output;
}

}  // namespace tdaher::learner::detail
