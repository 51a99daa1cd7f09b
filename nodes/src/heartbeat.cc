#include "tdaher/nodes/heartbeat.h"

#include <unistd.h>

#include <cstdlib>
#include <utility>

#include "tdaher/launch/supervisor.h"

namespace tdaher::nodes {

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

dds::NodeStatus status_of_this_node(const std::string& run, std::uint64_t run_id, const std::string& role) {
  static const std::uint32_t restarts = [] {
    const char* v = std::getenv(launch::kRestartsVariable);
    return v != nullptr ? static_cast<std::uint32_t>(std::strtoul(v, nullptr, 10)) : 0u;
  }();
  dds::NodeStatus s;
  s.run = run;
  s.run_id = run_id;
  s.role = role;
  s.host = host_name();
  s.pid = static_cast<std::uint32_t>(::getpid());
  s.restarts = restarts;
  s.timestamp_ns = now_ns();
  return s;
}

std::string node_state_text(const dds::NodeStatus& s) {
  if (s.state != dds::NodeState::kRunning) return dds::node_state_name(s.state);
  if (s.role == "replay") return "serving";
  if (s.role == "learner") return "training";
  if (s.role == "actor") return "collecting";
  return "running";
}

Heartbeat::Heartbeat(dds::Participant& participant, std::string run, std::uint64_t run_id, std::string role)
    : writer_(participant.writer<dds::NodeStatus>()),
      run_(std::move(run)),
      run_id_(run_id),
      role_(std::move(role)),
      last_(std::chrono::steady_clock::now()) {}

void Heartbeat::beat(const Fill& fill, bool now) {
  const auto t = std::chrono::steady_clock::now();
  if (!now && t - last_ <= std::chrono::seconds(1)) return;
  dds::NodeStatus s = status_of_this_node(run_, run_id_, role_);
  s.state = dds::NodeState::kRunning;
  fill(s, std::chrono::duration<double>(t - last_).count());
  (void)writer_.write(s);  // best effort: the next one replaces a lost one
  last_ = t;
}

void Heartbeat::stop(const Fill& fill) {
  beat(
      [&](dds::NodeStatus& s, double dt) {
        fill(s, dt);
        s.state = dds::NodeState::kStopping;
      },
      true);
}

}  // namespace tdaher::nodes
