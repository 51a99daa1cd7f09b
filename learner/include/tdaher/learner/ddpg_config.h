// Sizes and hyperparameters of the DDPG learner.
#pragma once

#include <cstdint>

#include "tdaher/learner/ddpg_hyperparams.h"
#include "tdaher/learner/precision.h"

namespace tdaher::learner {

struct DdpgConfig : DdpgHyperparams {
  int obs_dim = 0;
  int goal_dim = 0;
  int action_dim = 0;
  int target_update_every = 0;  // update() updates the targets after every this-many steps; 0: only update_target()
  float max_u = 1.0f;           // actions lie in [-max_u, max_u]
  std::uint64_t seed = 0;       // network initialisation
  // Threads of an update: its batch is cut into this many slices, one per thread (Ddpg::update).
  // A run is reproduced by the same count; 1 is the one-thread computation. The resolved count:
  // the config's ddpg.threads, whose 0 means one per core (experiment::ddpg_config).
  int threads = 1;
  // The nets' matrix products (Mlp::set_precision): fp32, or bf16 operands with fp32 sums. The
  // parameters, Adam and the target nets stay fp32 either way.
  Precision precision = Precision::kFp32;
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const DdpgConfig& config);

}  // namespace tdaher::learner
