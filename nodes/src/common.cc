#include "tdaher/nodes/common.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "tdaher/launch/supervisor.h"

namespace tdaher::nodes {

dds::ParticipantOptions participant_options(const config::RunConfig& c, const std::string& run) {
  dds::ParticipantOptions o;
  o.vendor = dds::parse_vendor(c.dds.vendor);
  o.domain_id = c.dds.domain_id;
  o.run = run;
  o.profile = c.dds.profile;
  o.peers = c.dds.peers;
  o.interfaces = c.dds.interfaces;
  o.udp_only = c.dds.transport == "udp";
  return o;
}

replay::Episode to_replay_episode(const dds::Episode& m, const std::string& run, const envs::TaskSpec& task) {
  if (m.run != run) throw std::invalid_argument("episode of run '" + m.run + "', expected '" + run + "'");
  const auto expect = [](const char* what, std::uint32_t got, int want) {
    if (got != static_cast<std::uint32_t>(want)) {
      throw std::invalid_argument(std::string("episode ") + what + " " + std::to_string(got) + ", expected " +
                                  std::to_string(want));
    }
  };
  expect("obs_dim", m.obs_dim, task.obs_dim());
  expect("goal_dim", m.goal_dim, envs::kGoalDim);
  expect("action_dim", m.action_dim, envs::kActionDim);
  expect("steps", m.steps, envs::kMaxEpisodeSteps);
  if (!std::isfinite(m.episode_return)) throw std::invalid_argument("episode_return is not finite");
  replay::Episode e{m.o, m.ag, m.g, m.u};
  replay::validate_episode({task.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps}, e);
  return e;
}

bool all_finite(const std::vector<float>& values) {
  return std::all_of(values.begin(), values.end(), [](float x) { return std::isfinite(x); });
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

dds::NodeStatus status_of_this_node(const std::string& run, const std::string& role) {
  static const std::uint32_t restarts = [] {
    const char* v = std::getenv(launch::kRestartsVariable);
    return v != nullptr ? static_cast<std::uint32_t>(std::strtoul(v, nullptr, 10)) : 0u;
  }();
  dds::NodeStatus s;
  s.run = run;
  s.role = role;
  s.host = host_name();
  s.pid = static_cast<std::uint32_t>(::getpid());
  s.restarts = restarts;
  s.timestamp_ns = now_ns();
  return s;
}

bool stopping(const NodeOptions& o) { return o.stop && o.stop->load(); }

std::string node_state_text(const dds::NodeStatus& s) {
  if (s.state != dds::NodeState::kRunning) return dds::node_state_name(s.state);
  if (s.role == "replay") return "serving";
  if (s.role == "learner") return "training";
  if (s.role == "actor") return "collecting";
  return "running";
}

Heartbeat::Heartbeat(dds::Participant& participant, std::string run, std::string role)
    : writer_(participant.writer<dds::NodeStatus>()),
      run_(std::move(run)),
      role_(std::move(role)),
      last_(std::chrono::steady_clock::now()) {}

void Heartbeat::beat(const Fill& fill, bool now) {
  const auto t = std::chrono::steady_clock::now();
  if (!now && t - last_ <= std::chrono::seconds(1)) return;
  dds::NodeStatus s = status_of_this_node(run_, role_);
  s.state = dds::NodeState::kRunning;
  fill(s, std::chrono::duration<double>(t - last_).count());
  (void)writer_.write(s);  // best effort: the next one replaces a lost one
  last_ = t;
}

void Heartbeat::stop(const Fill& fill) {
  beat([&](dds::NodeStatus& s, double dt) {
    fill(s, dt);
    s.state = dds::NodeState::kStopping;
  }, true);
}

void EvalRounds::add(const dds::EvalResult& r) {
  const int k = static_cast<int>(r.policy_version / static_cast<std::uint32_t>(per_));
  if (k < next_ || r.episodes == 0) return;
  auto& seen = seen_[k];
  if (std::find(seen.begin(), seen.end(), r.actor_id) != seen.end()) return;  // a restarted actor's repeat
  seen.push_back(r.actor_id);
  Round& round = pending_[k];
  if (round.actors == 0) {
    round.round = k;
    round.policy_version = r.policy_version;
  }
  round.policy_version = std::min(round.policy_version, r.policy_version);
  round.actors += 1;
  round.episodes += static_cast<int>(r.episodes);
  // A count of successes: rounded, so a round's rate is exactly the in-process trainer's.
  round.success_sum += std::round(static_cast<double>(r.success_rate) * r.episodes);
  round.return_sum += static_cast<double>(r.mean_return) * r.episodes;
}

void EvalRounds::skip_before(int round) {
  next_ = std::max(next_, round);
  pending_.erase(pending_.begin(), pending_.lower_bound(next_));
  seen_.erase(seen_.begin(), seen_.lower_bound(next_));
}

std::vector<EvalRounds::Round> EvalRounds::take_complete(bool flush) {
  std::vector<Round> out;
  while (!pending_.empty()) {
    auto it = pending_.begin();
    const bool later_started = pending_.size() > 1;
    if (!(flush || it->second.actors >= expected_ || later_started)) break;
    out.push_back(it->second);
    next_ = it->first + 1;
    seen_.erase(it->first);
    pending_.erase(it);
  }
  return out;
}

}  // namespace tdaher::nodes
