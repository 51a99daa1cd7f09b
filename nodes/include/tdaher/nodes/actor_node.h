// The actor node: `count` RolloutWorkers, one thread each, with actor ids first_id ..
// first_id + count - 1, publishing exploring episodes and, at each eval round (weights version v
// with v / schedule.versions_per_eval above the last round evaluated), train.n_test_rollouts
// deterministic episodes as one EvalResult. One NodeStatus a second (state "starting" until a replay matches it).
//  - async: each worker takes the newest PolicyWeights between episodes (random actions before
//    the first) and pauses while the replay's FlowControl says so (the rate limiter), from the
//    start until the first one arrives; weights only from the learner's writer and flow control
//    only from the replay's (sender_binding.h);
//  - lockstep: worker i is the in-process trainer's worker i (its seed stream); with every
//    version v it evaluates first if v starts a round, then runs train.rollouts_per_actor episodes.
#pragma once

#include <atomic>
#include <cstdint>

#include "tdaher/nodes/common.h"
#include "tdaher/nodes/wire_checks.h"

namespace tdaher::nodes {

// An async actor whose weights reader has taken nothing for dds.weights_timeout seconds since the
// learner's writer was last alive, while a weights writer is matched, ends with this code so that
// its supervisor (or systemd) starts a fresh one: Fast DDS 2.9's data-sharing reader can stop
// delivering for good after its writer's process died (docs/distributed.md, "Restarts"). 75 is
// sysexits.h's EX_TEMPFAIL.
inline constexpr int kExitWeightsReaderStuck = 75;

struct ActorCounters {
  std::atomic<std::int64_t> episodes{0}, env_steps{0}, evals{0};
  Drops drops;
};

class ActorNode {
 public:
  ActorNode(NodeOptions options, int first_id, int count);
  void run();  // until options.stop
  const ActorCounters& counters() const { return counters_; }

 private:
  NodeOptions options_;
  int first_id_, count_;
  ActorCounters counters_;
};

}  // namespace tdaher::nodes
