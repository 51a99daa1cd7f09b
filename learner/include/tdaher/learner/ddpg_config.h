// Sizes and hyperparameters of the DDPG learner; the defaults are baselines HER's
// (her/experiment/config.py) with clip_return = 1 / (1 - gamma).
#pragma once

#include <cstdint>

namespace tdaher::learner {

struct DdpgConfig {
  int obs_dim = 0;
  int goal_dim = 0;
  int action_dim = 0;
  int hidden = 256;  // units per hidden layer
  int layers = 3;    // hidden layers, in the actor and in the critic
  bool layer_norm = false;  // LayerNorm before each hidden ReLU, in the actor and the critic
  // Clipped double Q (TD3's, Fujimoto et al. 2018): two critics regress to one target made with
  // the smaller of their two target nets' values; the actor follows the first.
  bool twin_critics = false;
  float actor_lr = 1e-3f;
  float critic_lr = 1e-3f;
  float polyak = 0.95f;  // target = polyak * target + (1 - polyak) * main
  int target_update_every = 0;  // update() updates the targets after every this-many steps; 0: only update_target()
  float gamma = 0.98f;
  float action_l2 = 1.0f;     // weight of mean((pi / max_u)^2) in the actor loss
  float max_u = 1.0f;         // actions lie in [-max_u, max_u]
  float clip_return = 50.0f;  // TD targets are clipped to [-clip_return, 0]
  float norm_eps = 0.01f;     // floor of the normalisers' stddev
  float norm_clip = 5.0f;     // normalised inputs are clipped to ±norm_clip
  float clip_obs = 200.0f;    // raw observations and goals are clipped to ±clip_obs first
  std::uint64_t seed = 0;     // network initialisation
  // Threads of an update: its batch is cut into this many slices, one per thread (Ddpg::update).
  // A run is reproduced by the same count; 1 is the one-thread computation.
  int threads = 1;
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const DdpgConfig& config);

}  // namespace tdaher::learner
