// The replay node: stores the actors' episodes, owns HER relabelling, TDA and its participation
// factor eps, and serves batches only against the learner's credits (BatchRequests, from the
// learner's writer only: sender_binding.h), gated by the rate limiter (async) or by the cycle
// (lockstep: every actor's episodes of version v, then batches_per_cycle).
//
// Every Episode message is checked (run instance, dims, steps, sizes, finite and plausible
// values); a bad one is dropped and counted, never stored. Alongside the training batches it
// sends the learner one normaliser batch (kind NORMALIZER) per group of newly inserted episodes:
// T HER-relabelled transitions per episode, the baselines normaliser input, whose `episodes` are
// the learner's count of env steps and `successes` its train_success_rate. eps is computed here,
// from the actors' EvalResults (one observe() per eval round), and sent in every Batch. Its
// FlowControl (on change and once a second) pauses and resumes the actors.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "tdaher/nodes/common.h"
#include "tdaher/nodes/wire_checks.h"

namespace tdaher::nodes {

struct ReplayCounters {
  std::atomic<std::int64_t> received{0}, inserted{0}, batches{0}, norm_batches{0}, credits{0};
  Drops drops;
  std::atomic<std::int64_t> stale{0};  // lockstep: valid episodes of a cycle already inserted, ignored
  std::atomic<std::int64_t> lost{0};   // episodes missing from an actor's episode_seq (a jump past the next)
  // episodes delivered again (an episode_seq its writer sent before): dropped, also in drops.unexpected
  std::atomic<std::int64_t> repeats{0};
};

class ReplayNode {
 public:
  // `run_dir` non-empty: checkpoints/replay.bin there (the buffer, rate limiter counts and the
  // eval metrics eps has seen) after every train.checkpoint_every eval rounds and at a clean
  // stop; `resume`: start from that checkpoint if there is one.
  explicit ReplayNode(NodeOptions options, std::string run_dir = "", bool resume = false);
  // Runs until options.stop is set. Throws dds::Error when DDS cannot be set up.
  void run();
  const ReplayCounters& counters() const { return counters_; }

 private:
  NodeOptions options_;
  std::string run_dir_;
  bool resume_ = false;
  ReplayCounters counters_;
};

}  // namespace tdaher::nodes
