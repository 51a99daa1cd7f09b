// The learner node: grants the replay credits (dds.credits batches ahead), runs Ddpg::update on
// every training batch, updates its normalisers from the replay's normaliser batches
// (request_seq 0: T HER-relabelled transitions per new episode, as baselines' store_episode
// does; their size is the run's count of env steps), and after every train.batches_per_cycle
// updates runs update_target and publishes PolicyWeights version v+1 (version 0 at start).
// It closes an eval round when every actor reported (or a later round began), appends a row to
// RUN_DIR/progress.csv (the lockstep trainer's columns), prints it, and checkpoints. At the
// env-step budget it stops updating, publishes the next eval version, waits (bounded) for that
// last round, writes it, checkpoints and returns (lockstep: after the cycle that reaches the
// budget, whose weights become that next eval version, as the in-process trainer ends).
#pragma once

#include <string>
#include <vector>

#include "tdaher/nodes/common.h"
#include "tdaher/experiment/run_folder.h"

namespace tdaher::nodes {

class LearnerNode {
 public:
  // `resume`: if run_dir holds a checkpoint, continue from it (network, optimiser, normaliser,
  // update and env-step counts, progress.csv's rows up to it) instead of starting the run dir anew.
  LearnerNode(NodeOptions options, std::string run_dir, bool resume = false);
  // Returns 0 when the budget was reached, 1 when stopped early by options.stop.
  int run();
  const std::vector<experiment::EpochRow>& rows() const { return rows_; }

 private:
  NodeOptions options_;
  std::string run_dir_;
  bool resume_ = false;
  std::vector<experiment::EpochRow> rows_;
};

}  // namespace tdaher::nodes
