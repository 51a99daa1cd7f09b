// The actor loop: what one actor worker does, without DDS. Given the newest weights (NewestPolicy)
// it runs exploring episodes into an episode sink and, at each eval round, train.n_test_rollouts
// deterministic episodes into an eval sink. The in-process trainer calls collect() and evaluate()
// of its workers' loops itself; each actor node thread calls step() in a loop, and step() is
// where the two distributed schedules differ:
//  - async: between episodes take the newest weights; evaluate a round once when its first
//    version is seen (a (re)started actor only rounds that begin at a version it sees), or hand
//    that version to a BackgroundEvaluator (ActorSinks::round); pause while the replay says so.
//    Only actors 0 .. train.n_actors - 1 evaluate: a round is the config's (the in-process
//    trainer's n_actors x n_test_rollouts episodes) whatever the number of actors;
//  - lockstep: worker i is the in-process trainer's worker i (its seed stream); with every weights
//    version v: evaluate first when v starts a round, then train.rollouts_per_actor episodes.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/config/config.h"
#include "tdaher/experiment/schedule.h"

namespace tdaher::experiment {

// Weights a worker may act with: their version and the policy's parameters (already checked).
struct PolicyWeights {
  std::uint32_t version = 0;
  std::vector<float> params;
};

// The newest weights an actor process has received, shared by its worker threads.
class NewestPolicy {
 public:
  void offer(PolicyWeights weights);
  std::shared_ptr<const PolicyWeights> get() const;  // null before the first

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const PolicyWeights> newest_;
};

// One actor's deterministic test rollouts of one weights version.
struct EvalReport {
  int actor_id = 0;
  std::uint32_t policy_version = 0;
  int episodes = 0, successes = 0;
  std::vector<double> returns;  // per episode, in order
  double success_rate() const { return episodes ? static_cast<double>(successes) / episodes : 0.0; }
  double mean_return() const;
};

struct ActorSinks {
  // An exploring episode: the actor id, its per-actor sequence number, the version it acted with.
  std::function<void(int actor_id, std::uint64_t seq, std::uint32_t version, actor::EpisodeResult episode)> episode;
  std::function<void(const EvalReport& report)> eval;
  // Async, if set: a round's first version, to evaluate elsewhere instead of in step().
  std::function<void(std::shared_ptr<const PolicyWeights> weights)> round;
};

class ActorLoop {
 public:
  // A worker of the config's task and policy seeded with `seed` (stream_seed of the run's streams).
  // `verbose`: say on stderr when weights are refused or a lockstep worker joins late.
  ActorLoop(const config::RunConfig& config, const NodeSchedule& schedule, int actor_id, std::uint64_t seed,
            bool verbose = false);

  // Acts with `weights` from now on; throws std::invalid_argument for parameters of another size.
  void set_policy(const PolicyWeights& weights);
  std::uint32_t version() const { return version_; }
  int actor_id() const { return actor_id_; }
  // Async: whether this actor runs the test rounds (its id is below train.n_actors).
  bool evaluates_rounds() const { return actor_id_ < schedule_.actors; }
  // `n` exploring episodes with the current policy, in order.
  std::vector<actor::EpisodeResult> collect(int n);
  // `n` deterministic episodes with the current policy (`stop` ends it early: then fewer).
  EvalReport evaluate(int n, const std::function<bool()>& stop = {});
  // A round's test rollouts (train.n_test_rollouts) with the current policy into `sink`, unless
  // `stop` ended them before the first.
  void evaluate_round(const std::function<void(const EvalReport&)>& sink, const std::function<bool()>& stop);

  // One turn of the node's schedule: takes `newest` when it is new, evaluates when a round starts,
  // then (unless `paused`, async) runs one exploring episode (lockstep: rollouts_per_actor, once
  // per version) into `sinks`. False when there was nothing to do (no weights yet, lockstep: no
  // newer version, async: paused), so the caller may sleep.
  bool step(const std::shared_ptr<const PolicyWeights>& newest, bool paused, const ActorSinks& sinks,
            const std::function<bool()>& stop = {});
  // Versions between the newest seen and the one acted with (async).
  std::uint32_t lag() const { return lag_; }

  actor::RolloutWorker& worker() { return *worker_; }
  const actor::RolloutWorker& worker() const { return *worker_; }

 private:
  bool step_async(const std::shared_ptr<const PolicyWeights>& newest, bool paused, const ActorSinks& sinks,
                  const std::function<bool()>& stop);
  bool step_lockstep(const std::shared_ptr<const PolicyWeights>& newest, const ActorSinks& sinks,
                     const std::function<bool()>& stop);
  void publish(actor::EpisodeResult episode, const ActorSinks& sinks);

  NodeSchedule schedule_;
  int n_test_rollouts_;
  int actor_id_;
  bool verbose_;
  std::unique_ptr<actor::RolloutWorker> worker_;
  bool has_policy_ = false;
  std::uint32_t version_ = 0;
  std::uint32_t next_ = 0;  // lockstep: the version collected for next
  int last_round_ = 0;      // async: the last round evaluated
  std::uint64_t seq_ = 0;
  std::uint32_t lag_ = 0;
};

// An async actor's test rollouts on a thread of their own, with an env of their own, at the
// lowest CPU priority (nice 19, for that thread only): on a host whose cores the learner shares,
// the test episodes then take the time that the learner and the exploring episodes leave idle
// (its serial parts, the rate limiter's pauses) instead of taking cores from them, and
// exploring goes on during a round's tests. Rounds are evaluated in the order submitted, each
// with its own weights; pending() lets the caller stop exploring while the tests fall behind.
class BackgroundEvaluator {
 public:
  // `seed` seeds the evaluator's own worker; `sink` gets each round's report (on the
  // evaluator's thread), `stop` ends a round early and the thread.
  BackgroundEvaluator(const config::RunConfig& config, const NodeSchedule& schedule, int actor_id, std::uint64_t seed,
                      std::function<void(const EvalReport&)> sink, std::function<bool()> stop);
  ~BackgroundEvaluator();  // ends the thread (at the end of a running episode)
  BackgroundEvaluator(const BackgroundEvaluator&) = delete;
  BackgroundEvaluator& operator=(const BackgroundEvaluator&) = delete;

  void submit(std::shared_ptr<const PolicyWeights> weights);
  // Rounds submitted and not yet reported, the running one included.
  int pending() const;

 private:
  void run();

  ActorLoop loop_;
  std::function<void(const EvalReport&)> sink_;
  std::function<bool()> stop_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<const PolicyWeights>> queue_;
  bool running_ = false, done_ = false;
  std::thread thread_;
};

}  // namespace tdaher::experiment
