// What the distributed nodes share: their options, the conversions between the algorithm's
// structs and the wire's, and the eval rounds. The numbers the schedules run on (publish and eval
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
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tdaher/config/config.h"
#include "tdaher/dds/dds.h"
#include "tdaher/envs/reward.h"
#include "tdaher/envs/task.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::nodes {

struct NodeOptions {
  config::RunConfig config;
  std::string run;                  // DDS topic prefix and the run name every message carries
  std::uint64_t run_id = 0;         // the run instance every message carries; 0: default_run_id(run)
  std::string identity;             // with dds.security: the certificate it proves (replay, learner, actor-ID)
  int expected_actors = 1;          // actor workers of the run (eval rounds close when all reported)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGTERM) to end the node cleanly
  bool verbose = true;              // log to stderr
};

// "actor-ID": the DDS Security identity of the actor process whose first worker is ID (the
// others are "replay", "learner" and "monitor", the role names).
std::string actor_identity(int first_id);

// The participant of a node of `run`. With dds.security.enabled, it proves `identity`
// (dds.security.dir/IDENTITY.pem and .key, from `tdaher security init`); throws
// std::invalid_argument naming a missing file.
dds::ParticipantOptions participant_options(const config::RunConfig& config, const std::string& run,
                                            const std::string& identity = "");

// Why this config may not start a node: dds.peers or a non-loopback dds.interfaces without
// dds.security or dds.insecure (a multi-host run without DDS Security is open to anyone who
// reaches its hosts, docs/security.md); empty when it may. A custom dds.profile is the user's.
std::string network_exposure_problem(const config::RunConfig& config);

// The run instance id (every message's run_id). `tdaher train` draws a new one per run and hands
// it to its nodes (--run-id), so that a second run of the same name on the domain, or a program
// that writes our messages without reading the run's, is told apart and dropped. Nodes started
// by hand without --run-id use default_run_id(run), so that a cluster's nodes agree by default.
std::uint64_t default_run_id(const std::string& run);  // FNV-1a of the name
std::uint64_t new_run_id();                            // random, never 0
std::string run_id_text(std::uint64_t id);             // 16 hex digits
// 1 to 16 hex digits, not 0; throws std::invalid_argument saying what is wrong.
std::uint64_t parse_run_id(const std::string& text);

// Messages a node refused, by reason (NodeStatus.dropped_*); `unsent` counts its own writes that
// DDS refused. `dropped` in NodeStatus is total().
struct Drops {
  std::atomic<std::int64_t> foreign{0};     // another run instance, or another run's name
  std::atomic<std::int64_t> invalid{0};     // malformed, non-finite or implausible
  std::atomic<std::int64_t> unexpected{0};  // well-formed, but not from this run's state
  std::atomic<std::int64_t> unsent{0};
  std::int64_t total() const { return foreign + invalid + unexpected + unsent; }
  void fill(dds::NodeStatus& status) const;
  // "N dropped (F of another run instance, I invalid, U unexpected, W unsent)", for a node's last line.
  std::string text() const;
};

// What an honest actor's episode cannot fail, beyond shapes and finite values: the bounds of
// the Fetch world (no coordinate beyond kMaxAbsPosition metres, no observation beyond
// kMaxAbsObservation, actions within max_u) and a return that the rewards recomputed from its
// achieved and desired goals confirm (within kReturnTolerance: float rounding at the threshold).
inline constexpr float kMaxAbsPosition = 10.0f;
inline constexpr float kMaxAbsObservation = 1000.0f;
inline constexpr double kReturnTolerance = 2.0;
struct EpisodeCheck {
  const envs::TaskSpec& task;
  float max_u = 1.0f;
  replay::RewardFn reward;  // the run's (experiment::reward_fn)
};

// Checks a received Episode against the run and task (run name, dims, steps, sizes, finite and
// plausible values) and converts it. Throws std::invalid_argument saying what is wrong.
replay::Episode to_replay_episode(const dds::Episode& message, const std::string& run, const EpisodeCheck& check);

// What a received Batch must match: the run's dims, its training batch size and episode length.
struct BatchShape {
  int obs_dim = 0, goal_dim = 0, action_dim = 0;
  int batch_size = 0;         // train.batch_size: every training batch
  int steps_per_episode = 0;  // T: a normaliser batch holds episodes x T transitions
};
// Shapes match, a normaliser batch holds whole episodes (its count is the run's env steps) and
// no more successes than episodes, a training batch has exactly batch_size rows, and every value
// is finite (a NaN would spread through every weight).
bool batch_fits(const dds::Batch& batch, const BatchShape& shape);

// Every value is finite (no NaN, no +-Inf).
bool all_finite(const std::vector<float>& values);

std::string host_name();
std::uint64_t now_ns();
// A NodeStatus of this process with what every role reports the same way filled in: run, run_id, role,
// host, pid, restarts (the supervisor's $TDAHER_RESTARTS, 0 without one) and the timestamp.
dds::NodeStatus status_of_this_node(const std::string& run, std::uint64_t run_id, const std::string& role);
bool stopping(const NodeOptions& options);
// The state as a user reads it: running is "serving" (replay), "training" (learner) or
// "collecting" (actor); the others are dds::node_state_name's.
std::string node_state_text(const dds::NodeStatus& status);

// A node's NodeStatus writer: one report a second (best effort), stamped by status_of_this_node.
class Heartbeat {
 public:
  using Fill = std::function<void(dds::NodeStatus& status, double seconds_since_last)>;
  Heartbeat(dds::Participant& participant, std::string run, std::uint64_t run_id, std::string role);
  // Sends a report when a second has passed since the last (or at once with `now`); `fill`
  // completes it (its state, rates over seconds_since_last and counters).
  void beat(const Fill& fill, bool now = false);
  // The last report, state NodeState::kStopping.
  void stop(const Fill& fill);

 private:
  dds::Writer<dds::NodeStatus> writer_;
  std::string run_;
  std::uint64_t run_id_;
  std::string role_;
  std::chrono::steady_clock::time_point last_;
};

// The actor workers that report each eval round: lockstep, train.n_actors; async, the first
// train.n_actors of the run's `actors` (experiment::ActorLoop::evaluates_rounds).
int eval_actors(const experiment::NodeSchedule& schedule, int actors);

// Collects EvalResults into rounds (round = policy_version / versions_per_eval), one result per
// actor per round. A round is complete when `expected` actors reported, or when a later round
// has started (actors that died in between do not hold it up).
class EvalRounds {
 public:
  struct Round {
    int round = 0;
    std::uint32_t policy_version = 0;  // the lowest version reported for it
    int actors = 0, episodes = 0;
    double success_sum = 0, return_sum = 0;  // weighted by episodes
    double success_rate() const { return episodes ? success_sum / episodes : 0.0; }
    double mean_return() const { return episodes ? return_sum / episodes : 0.0; }
  };
  EvalRounds(int versions_per_eval, int expected) : per_(versions_per_eval), expected_(expected) {}
  // false, and nothing kept, for a result that cannot be the run's: an actor id outside
  // 0..expected-1, or a version above `newest_version` (the newest published, where known).
  // A repeat (a restarted actor's) or a result for a finished round is ignored (true).
  bool add(const dds::EvalResult& result, std::uint32_t newest_version = UINT32_MAX);
  // Whether add() would keep or ignore `result` rather than refuse it (checked before its
  // sender is bound: nodes/sender_binding.h).
  bool plausible(const dds::EvalResult& result, std::uint32_t newest_version = UINT32_MAX) const;
  // Rounds below `round` are over (a resumed learner's earlier ones): their results are ignored.
  void skip_before(int round);
  // Completed rounds not yet returned, in order. `flush`: every pending round counts as complete.
  std::vector<Round> take_complete(bool flush = false);

 private:
  int per_, expected_;
  int next_ = 1;  // the first round not yet returned
  std::map<int, Round> pending_;
  std::map<int, std::vector<std::uint32_t>> seen_;  // actor ids per round
};

}  // namespace tdaher::nodes
