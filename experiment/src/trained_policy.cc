#include "tdaher/experiment/trained_policy.h"

#include <filesystem>
#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/learner/relay.h"

namespace tdaher::experiment {

namespace fs = std::filesystem;

TrainedPolicy::TrainedPolicy(const std::string& run_dir_or_checkpoint) {
  const fs::path given(run_dir_or_checkpoint);
  if (fs::is_directory(given)) {
    run_dir_ = given.string();
    checkpoint_ = learner_checkpoint_path(run_dir_);
  } else if (fs::is_regular_file(given)) {
    checkpoint_ = given.string();
    run_dir_ = fs::absolute(given).parent_path().parent_path().string();  // DIR/checkpoints/FILE
  } else {
    throw std::runtime_error("no run or checkpoint at '" + run_dir_or_checkpoint + "'");
  }
  const fs::path config_path = fs::path(run_dir_) / "config.yaml";
  if (!fs::exists(config_path)) {
    throw std::runtime_error("no run at '" + run_dir_ + "': " + config_path.string() + " is missing" +
                             (fs::is_directory(given)
                                  ? ""
                                  : " (a checkpoint is read with DIR/config.yaml of its run, DIR/checkpoints/FILE)"));
  }
  if (!fs::exists(checkpoint_))
    throw std::runtime_error("run '" + run_dir_ + "' has no checkpoint yet (" + checkpoint_ + ")");
  config_ = config::load(config_path.string());
  net_ = ddpg_config(config_);
  relay_ = config_.her.relay;
  learner::Ddpg ddpg(net_);
  load_learner_checkpoint(checkpoint_, ddpg);
  parameters_ = ddpg.policy_parameters();
  policy_.emplace(net_, parameters_);
}

void TrainedPolicy::act(const float* o, const float* g, int n, float* u) {
  if (n <= 0) return;
  if (relay_) {
    wide_goals_.resize(static_cast<std::size_t>(n) * learner::relay::kInputGoalDim);
    learner::relay::widen_goals(learner::relay::Task::kGoal, g, n, wide_goals_.data());
    g = wide_goals_.data();
  }
  // Row by row, as a test episode acts (one row per step): a product over many rows may round
  // in another order, by about 1e-6.
  const int od = net_.obs_dim, gd = net_.goal_dim, ad = net_.action_dim;
  for (int i = 0; i < n; ++i) policy_->act(o + i * od, g + i * gd, 1, u + i * ad);
}

}  // namespace tdaher::experiment
