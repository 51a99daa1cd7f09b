// The replay node: stores the actors' episodes, owns HER relabelling, TDA and its participation
// factor eps, and serves batches only against the learner's credits, gated by the rate limiter.
//
// Every Episode message is validated (run, dims, steps, sizes, finite values); a bad one is
// dropped and counted, never stored. Alongside the training batches it sends the learner one
// "normaliser batch" (Batch.request_seq = 0) per group of newly inserted episodes: T
// HER-relabelled transitions per episode, the baselines normaliser input, whose size is also the
// learner's count of env steps; its `augmented` field counts the successful episodes among them
// (the learner's train_success_rate). eps is computed here, from the actors' EvalResults (one observe()
// per eval round), and reported in every Batch.
#pragma once

#include <atomic>
#include <cstdint>

#include "tdaher/nodes/common.h"

namespace tdaher::nodes {

struct ReplayCounters {
  std::atomic<std::int64_t> received{0}, inserted{0}, dropped{0}, batches{0}, norm_batches{0}, credits{0};
};

class ReplayNode {
 public:
  explicit ReplayNode(NodeOptions options);
  // Runs until options.stop is set. Throws dds::Error when DDS cannot be set up.
  void run();
  const ReplayCounters& counters() const { return counters_; }

 private:
  NodeOptions options_;
  ReplayCounters counters_;
};

}  // namespace tdaher::nodes
