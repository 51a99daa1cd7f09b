// What every distributed node is started with (NodeOptions), and the protocol they share. Beside
// it: participant.h (the node's DDS participant), run_id.h, wire_checks.h (what a received message
// must pass), heartbeat.h (NodeStatus), sender_binding.h, and experiment/eval_rounds.h. The numbers the schedules run on (publish and eval
// cadence, budget, the async rate limiter) are experiment::node_schedule's (experiment/schedule.h);
// docs/distributed.md describes both schedules:
//  - both: the learner publishes PolicyWeights version 0 at start and v+1 after every
//    train.batches_per_cycle updates (one "cycle"); an "eval round" k is reached when a weights
//    version v with v / train.cycles_per_epoch = k >= 1 is first seen; each actor worker of the
//    round (eval_actors: the first train.n_actors) then runs train.n_test_rollouts deterministic
//    episodes and publishes one EvalResult (policy_version = v).
//    Round k is progress.csv's epoch k - 1;
//  - async (dds.schedule: async): actors collect freely with the newest weights; the replay holds
//    sampled / inserted transitions at dds.samples_per_insert with the RateLimiter; while inserts
//    are ahead its FlowControl says accept_episodes false (NodeStatus state kThrottling), and
//    actors pause until it says true;
//  - lockstep (dds.schedule: lockstep): the in-process trainer's order. Actor worker i (of
//    train.n_actors) runs train.rollouts_per_actor episodes with every version v; the replay inserts
//    cycle v's episodes in actor-id order once all are in, then serves the normaliser batch and
//    exactly batches_per_cycle batches; the random streams are the trainer's (experiment::stream_seed).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "tdaher/config/config.h"

namespace tdaher::nodes {

struct NodeOptions {
  config::RunConfig config;
  std::string run;                          // DDS topic prefix and the run name every message carries
  std::uint64_t run_id = 0;                 // the run instance every message carries; 0: default_run_id(run)
  std::string identity;                     // with dds.security: the certificate it proves (replay, learner, actor-ID)
  int expected_actors = 1;                  // actor workers of the run (eval rounds close when all reported)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGTERM) to end the node cleanly
  bool verbose = true;                      // log to stderr
};

inline bool stopping(const NodeOptions& options) { return options.stop && options.stop->load(); }

}  // namespace tdaher::nodes
