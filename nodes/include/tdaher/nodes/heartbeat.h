// A node's NodeStatus: what every role reports the same way, and the writer that sends it once a
// second.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "tdaher/dds/dds.h"

namespace tdaher::nodes {

std::string host_name();
std::uint64_t now_ns();
// A NodeStatus of this process with what every role reports the same way filled in: run, run_id, role,
// host, pid, restarts (the supervisor's $TDAHER_RESTARTS, 0 without one) and the timestamp.
dds::NodeStatus status_of_this_node(const std::string& run, std::uint64_t run_id, const std::string& role);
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

}  // namespace tdaher::nodes
