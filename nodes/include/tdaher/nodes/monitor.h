// The data behind `tdaher monitor`: a read-only participant on a run's NodeStatus and EvalResult
// topics that keeps one entry per node (role, host, pid) with its last report, when that report
// arrived here, and the latest eval round's test success. It publishes nothing, so watching a
// run does not change it. Pure data: printing is the command's (app/monitor_command.cc).
//
// Both topics are volatile: a monitor sees the reports sent after it joined, so a node shows up
// within about a second of discovery, and a test success only after the next eval round.
//
// Not thread-safe: one thread calls poll() and snapshot().
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "tdaher/config/config.h"
#include "tdaher/dds/dds.h"
#include "tdaher/experiment/eval_rounds.h"
#include "tdaher/nodes/common.h"

namespace tdaher::nodes {

struct MonitorOptions {
  config::RunConfig config;                     // dds.vendor, dds.domain_id and train.cycles_per_epoch are used
  std::string run;                              // the run to watch (topic prefix; reports of other runs are ignored)
  int expected_actors = 0;                      // actor workers per eval round; 0: report the latest round seen
  std::chrono::milliseconds stale_after{5000};  // no report for longer: the node is stale
};

class Monitor {
 public:
  using Clock = std::chrono::steady_clock;

  struct Node {
    dds::NodeStatus status;      // its last report
    Clock::time_point received;  // when that report arrived here (our clock, not the sender's)
    std::uint64_t reports = 0;   // reports received from it
    double heartbeat_age_s = 0;  // seconds since `received`, at the snapshot's time
    bool stale = false;          // heartbeat_age_s > stale_after
  };

  // The test success of the latest eval round (its progress.csv epoch: the run clock's round_epoch).
  struct TestSuccess {
    int round = 0;
    int epoch = 0;
    std::uint32_t policy_version = 0;  // the lowest version an actor reported for the round
    int actors = 0, episodes = 0;      // actor workers and test episodes it covers
    double success_rate = 0, mean_return = 0;
    // Every expected actor reported, or a later round began; always false without
    // expected_actors (who is still missing is not known then).
    bool complete = false;
    double age_s = 0;  // seconds since its last result arrived
  };

  struct Snapshot {
    std::string run;
    dds::Vendor vendor = dds::Vendor::kFastDds;
    int domain_id = 0;
    std::vector<Node> nodes;  // replay, learner, then actors by pid, then any other role
    std::optional<TestSuccess> test;
    std::uint64_t ignored = 0;  // samples naming another run, or without role
  };

  // Joins the run's domain; throws dds::Error (bad vendor, domain or run name).
  explicit Monitor(MonitorOptions options);

  // Takes every report that arrived, waiting up to `timeout` for the first one.
  void poll(std::chrono::milliseconds timeout);
  // The state at time `now` (a later `now` ages the heartbeats: how stale detection is tested).
  Snapshot snapshot(Clock::time_point now = Clock::now()) const;

  // Status writers discovered (one per node of the run), and nodes heard from: more matched than
  // seen means reports are still on their way.
  std::size_t matched_writers() const { return statuses_.matched(); }
  std::size_t nodes_seen() const { return nodes_.size(); }

 private:
  using Key = std::tuple<std::string, std::string, std::uint32_t>;  // role, host, pid
  void accept(const dds::NodeStatus& status, Clock::time_point now);
  void accept(const dds::EvalResult& result, Clock::time_point now);

  MonitorOptions options_;
  experiment::NodeSchedule schedule_;  // the run clock: which round a result is of
  dds::Participant participant_;
  dds::Reader<dds::NodeStatus> statuses_;
  dds::Reader<dds::EvalResult> evals_;
  std::map<Key, Node> nodes_;
  std::uint64_t ignored_ = 0;
  // With expected_actors: rounds close as the learner closes them.
  std::optional<experiment::EvalRounds> rounds_;
  // Otherwise: the highest round seen, and the actor ids counted in it.
  experiment::EvalRounds::Round latest_;
  std::vector<std::uint32_t> latest_actors_;
  std::optional<TestSuccess> test_;
  Clock::time_point test_received_{};
};

}  // namespace tdaher::nodes
