// The learner node: grants the replay credits (dds.credits batches ahead), runs Ddpg::update on
// every training batch, updates its normalisers from the replay's normaliser batches (kind
// NORMALIZER: T HER-relabelled transitions per new episode, as baselines' store_episode does;
// their episodes are the run's count of env steps), and every schedule.updates_per_version
// updates publishes PolicyWeights version v+1 (version 0, or a resumed run's next, at start).
// Batches and the replay's FlowControl count only from the replay's writers, eval results of
// actor i only from its writer (sender_binding.h); a new replay writer's FlowControl means a
// restarted replay, whose credits are granted anew. It closes an eval round when every actor
// reported (or a later round began), appends a row to RUN_DIR/progress.csv (the lockstep
// trainer's columns), prints it, and checkpoints. At the env-step budget it stops updating,
// publishes the next eval version, waits (bounded) for that last round, writes it, checkpoints
// and returns (lockstep: after the cycle that reaches the budget, whose weights become that next
// eval version, as the in-process trainer ends).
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
