#include "tdaher/learner/ddpg.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "actor_io.h"

namespace tdaher::learner {
namespace {

// Distinct initialisation streams for the actor and the critics from one config seed.
constexpr std::uint64_t kCriticSeedOffset = 0x9E3779B97F4A7C15ULL;
constexpr std::uint64_t kCritic2SeedOffset = 0xD1B54A32D192ED03ULL;

Mlp make_critic(const DdpgConfig& config, std::uint64_t seed_offset = kCriticSeedOffset) {
  return Mlp(config.obs_dim + config.goal_dim + config.action_dim,
             std::vector<int>(static_cast<std::size_t>(config.layers), config.hidden), 1,
             OutputActivation::kIdentity, config.seed + seed_offset, detail::hidden_norm(config));
}

void check_batch(const TransitionBatch& batch, const DdpgConfig& config) {
  const auto n = static_cast<std::size_t>(batch.size);
  const auto obs = static_cast<std::size_t>(config.obs_dim);
  if (batch.size <= 0 || batch.o.size() != n * obs || batch.o2.size() != n * obs ||
      batch.g.size() != n * static_cast<std::size_t>(config.goal_dim) ||
      batch.u.size() != n * static_cast<std::size_t>(config.action_dim) || batch.r.size() != n) {
    throw std::invalid_argument("Ddpg::update: TransitionBatch of size " +
                                std::to_string(batch.size) +
                                " does not have size x {obs, goal, action, obs, 1} values in "
                                "{o, g, u, o2, r}");
  }
}

detail::InputNormalization input_normalization(const Normalizer& obs, const Normalizer& goal) {
  return {obs.mean(), obs.stddev(), goal.mean(), goal.stddev()};
}

void polyak_average(float polyak, std::span<const float> main, std::span<float> target) {
  const auto n = static_cast<Eigen::Index>(target.size());
  Eigen::Map<Eigen::ArrayXf> t(target.data(), n);
  t = polyak * t + (1.0f - polyak) * Eigen::Map<const Eigen::ArrayXf>(main.data(), n);
}

}  // namespace

void validate(const DdpgConfig& c) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("DdpgConfig: ") + what);
  };
  require(c.obs_dim > 0 && c.goal_dim > 0 && c.action_dim > 0,
          "obs_dim, goal_dim and action_dim must be positive");
  require(c.hidden > 0 && c.layers >= 0, "hidden must be positive and layers non-negative");
  require(c.actor_lr > 0 && c.critic_lr > 0, "learning rates must be positive");
  require(c.polyak >= 0 && c.polyak <= 1, "polyak must lie in [0, 1]");
  require(c.target_update_every >= 0, "target_update_every must be non-negative");
  require(c.gamma >= 0 && c.gamma <= 1, "gamma must lie in [0, 1]");
  require(c.action_l2 >= 0, "action_l2 must be non-negative");
  require(c.max_u > 0 && c.clip_return > 0 && c.clip_obs > 0,
          "max_u, clip_return and clip_obs must be positive");
  require(c.norm_eps > 0 && c.norm_clip > 0, "norm_eps and norm_clip must be positive");
}

Ddpg::Ddpg(const DdpgConfig& config)
    : config_(config),
      actor_((validate(config), detail::make_actor(config, config.seed))),
      critic_(make_critic(config)),
      target_actor_(actor_),
      target_critic_(critic_),
      actor_adam_(actor_.num_parameters(), config.actor_lr),
      critic_adam_(critic_.num_parameters(), config.critic_lr),
      obs_normalizer_(config.obs_dim, config.norm_eps, config.norm_clip),
      goal_normalizer_(config.goal_dim, config.norm_eps, config.norm_clip) {
  if (config.twin_critics) {
    Mlp critic2 = make_critic(config, kCritic2SeedOffset);
    Mlp target2 = critic2;
    Adam adam(critic2.num_parameters(), config.critic_lr);
    twin_.emplace(TwinCritic{std::move(critic2), std::move(target2), std::move(adam)});
  }
}

void Ddpg::act(const float* o, const float* g, int n, float* u) {
  act_inputs_.resize(config_.obs_dim + config_.goal_dim, n);
  const detail::InputNormalization normalization =
      input_normalization(obs_normalizer_, goal_normalizer_);
  detail::write_actor_input(config_, normalization, o, g, n, act_inputs_);
  detail::write_actions(actor_.forward(act_inputs_), config_.max_u, u);
}

void Ddpg::update_normalizers(const float* o, const float* g, int n) {
  const float clip = config_.clip_obs;
  const Eigen::MatrixXf obs =
      Eigen::Map<const Eigen::MatrixXf>(o, config_.obs_dim, n).cwiseMax(-clip).cwiseMin(clip);
  const Eigen::MatrixXf goal =
      Eigen::Map<const Eigen::MatrixXf>(g, config_.goal_dim, n).cwiseMax(-clip).cwiseMin(clip);
  obs_normalizer_.update(obs.data(), n);
  goal_normalizer_.update(goal.data(), n);
  obs_normalizer_.recompute_stats();
  goal_normalizer_.recompute_stats();
}

UpdateStats Ddpg::update(const TransitionBatch& batch) {
  check_batch(batch, config_);
  const int n = batch.size;
  const int obs_goal = config_.obs_dim + config_.goal_dim;
  const auto batch_size = static_cast<float>(n);
  const auto actions = static_cast<float>(config_.action_dim);
  inputs_.resize(obs_goal + config_.action_dim, n);
  auto observed = inputs_.topRows(obs_goal);
  auto action_rows = inputs_.bottomRows(config_.action_dim);
  const detail::InputNormalization normalization =
      input_normalization(obs_normalizer_, goal_normalizer_);

  // TD targets from the target nets at o2 (the goal does not change within a transition).
  detail::write_actor_input(config_, normalization, batch.o2.data(), batch.g.data(), n, inputs_);
  action_rows = target_actor_.forward(observed);  // tanh output = pi_targ / max_u
  const Eigen::MatrixXf& q_next1 = target_critic_.forward(inputs_);
  const Eigen::MatrixXf& q_next = twin_ ? (q_min_ = q_next1.cwiseMin(twin_->target.forward(inputs_))) : q_next1;
  const Eigen::Map<const Eigen::RowVectorXf> rewards(batch.r.data(), n);
  targets_ = (rewards.array() + config_.gamma * q_next.array())
                 .max(-config_.clip_return)
                 .min(0.0f)
                 .matrix();

  // Actor gradient through the critic as it is now. The critic sees pi / max_u, which is the
  // actor net's tanh output itself, so d loss / d output needs no max_u factor.
  detail::write_actor_input(config_, normalization, batch.o.data(), batch.g.data(), n, inputs_);
  const Eigen::MatrixXf& pi = actor_.forward(observed);
  action_rows = pi;
  const Eigen::MatrixXf& q_pi = critic_.forward(inputs_);
  const float actor_loss =
      -q_pi.mean() + config_.action_l2 * pi.squaredNorm() / (batch_size * actions);
  q_grad_.setConstant(1, n, -1.0f / batch_size);
  critic_.backward_input(q_grad_, critic_input_grad_);
  actor_output_grad_ = critic_input_grad_.bottomRows(config_.action_dim) +
                       (2.0f * config_.action_l2 / (batch_size * actions)) * pi;
  actor_.zero_grad();
  actor_.backward(actor_output_grad_, nullptr);

  // Critic gradient on the stored actions.
  action_rows =
      Eigen::Map<const Eigen::MatrixXf>(batch.u.data(), config_.action_dim, n) / config_.max_u;
  const Eigen::MatrixXf& q = critic_.forward(inputs_);
  const float q_mean = q.mean();
  const float critic_loss = (q - targets_).squaredNorm() / batch_size;
  q_grad_ = (2.0f / batch_size) * (q - targets_);
  critic_.zero_grad();
  critic_.backward(q_grad_, nullptr);
  if (twin_) {
    const Eigen::MatrixXf& q2 = twin_->critic.forward(inputs_);
    q_grad_ = (2.0f / batch_size) * (q2 - targets_);
    twin_->critic.zero_grad();
    twin_->critic.backward(q_grad_, nullptr);
  }

  const auto finite = [](std::span<const float> v) {
    return Eigen::Map<const Eigen::ArrayXf>(v.data(), static_cast<Eigen::Index>(v.size())).isFinite().all();
  };
  if (!std::isfinite(critic_loss) || !std::isfinite(actor_loss) || !finite(actor_.gradients()) ||
      !finite(critic_.gradients()) || (twin_ && !finite(twin_->critic.gradients()))) {
    return {critic_loss, actor_loss, q_mean, /*skipped=*/true};
  }
  actor_adam_.step(actor_.parameters(), actor_.gradients());
  critic_adam_.step(critic_.parameters(), critic_.gradients());
  if (twin_) twin_->adam.step(twin_->critic.parameters(), twin_->critic.gradients());
  ++num_updates_;
  if (config_.target_update_every > 0 && num_updates_ % config_.target_update_every == 0) update_target();
  return {critic_loss, actor_loss, q_mean};
}

void Ddpg::update_target() {
  polyak_average(config_.polyak, actor_.parameters(), target_actor_.parameters());
  polyak_average(config_.polyak, critic_.parameters(), target_critic_.parameters());
  if (twin_) polyak_average(config_.polyak, twin_->critic.parameters(), twin_->target.parameters());
}

std::vector<float> Ddpg::policy_parameters() const {
  std::vector<float> flat(actor_.parameters().begin(), actor_.parameters().end());
  const std::vector<float> normalization =
      detail::pack_normalization(obs_normalizer_, goal_normalizer_);
  flat.insert(flat.end(), normalization.begin(), normalization.end());
  return flat;
}

}  // namespace tdaher::learner
