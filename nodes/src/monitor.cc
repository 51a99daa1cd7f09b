#include "tdaher/nodes/monitor.h"

#include <algorithm>

#include "tdaher/experiment/schedule.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/wire_checks.h"

namespace tdaher::nodes {
namespace {

// replay, learner, actors, then any other role; ties by pid.
int role_rank(const std::string& role) {
  if (role == "replay") return 0;
  if (role == "learner") return 1;
  if (role == "actor") return 2;
  return 3;
}

Monitor::TestSuccess test_success(const experiment::EvalRounds::Round& r, bool complete,
                                  const experiment::NodeSchedule& clock) {
  Monitor::TestSuccess t;
  t.round = r.round;
  t.epoch = clock.round_epoch(r.round);
  t.policy_version = r.policy_version;
  t.actors = r.actors;
  t.episodes = r.episodes;
  t.success_rate = r.success_rate();
  t.mean_return = r.mean_return();
  t.complete = complete;
  return t;
}

}  // namespace

Monitor::Monitor(MonitorOptions options)
    : options_(std::move(options)),
      schedule_(experiment::node_schedule(options_.config)),
      participant_(participant_options(options_.config, options_.run, "monitor")),
      statuses_(participant_.reader<dds::NodeStatus>()),
      evals_(participant_.reader<dds::EvalResult>()) {
  if (options_.expected_actors > 0) {
    rounds_.emplace(schedule_, experiment::eval_actors(schedule_, options_.expected_actors));
  }
}

void Monitor::poll(std::chrono::milliseconds timeout) {
  dds::NodeStatus s;
  dds::EvalResult e;
  // wait on the status stream (about one report per node per second); drain both after
  bool got = statuses_.take(s, timeout);
  while (got) {
    accept(s, Clock::now());
    got = statuses_.take(s, std::chrono::milliseconds(0));
  }
  while (evals_.take(e, std::chrono::milliseconds(0))) accept(e, Clock::now());
}

void Monitor::accept(const dds::NodeStatus& s, Clock::time_point now) {
  if (s.run != options_.run || s.role.empty() || !dds::known(s.state)) {
    ++ignored_;
    return;
  }
  Node& n = nodes_[Key{s.role, s.host, s.pid}];
  n.status = s;
  n.received = now;
  n.reports += 1;
}

void Monitor::accept(const dds::EvalResult& r, Clock::time_point now) {
  if (r.run != options_.run) {
    ++ignored_;
    return;
  }
  if (rounds_) {
    rounds_->add(round_result(r));
    for (const auto& round : rounds_->take_complete()) {
      test_ = test_success(round, true, schedule_);
      test_received_ = now;
    }
    return;
  }
  // the latest round seen, one result per actor (a restarted actor's repeat is not counted)
  const int k = schedule_.rounds_by(r.policy_version);
  if (k < 1 || r.episodes == 0 || k < latest_.round) return;
  if (k > latest_.round) {
    latest_ = experiment::EvalRounds::Round{};
    latest_.round = k;
    latest_.policy_version = r.policy_version;
    latest_actors_.clear();
  }
  if (std::find(latest_actors_.begin(), latest_actors_.end(), r.actor_id) != latest_actors_.end()) return;
  latest_actors_.push_back(r.actor_id);
  latest_.policy_version = std::min(latest_.policy_version, r.policy_version);
  latest_.actors += 1;
  latest_.episodes += static_cast<int>(r.episodes);
  latest_.success_sum += static_cast<double>(r.success_rate) * r.episodes;
  latest_.return_sum += static_cast<double>(r.mean_return) * r.episodes;
  test_ = test_success(latest_, false, schedule_);
  test_received_ = now;
}

Monitor::Snapshot Monitor::snapshot(Clock::time_point now) const {
  Snapshot snap;
  snap.run = options_.run;
  snap.vendor = participant_.vendor();
  snap.domain_id = participant_.domain_id();
  snap.ignored = ignored_;
  for (const auto& [key, node] : nodes_) {
    Node n = node;
    n.heartbeat_age_s = std::chrono::duration<double>(now - n.received).count();
    n.stale = now - n.received > options_.stale_after;
    snap.nodes.push_back(std::move(n));
  }
  std::sort(snap.nodes.begin(), snap.nodes.end(), [](const Node& a, const Node& b) {
    const int ra = role_rank(a.status.role), rb = role_rank(b.status.role);
    if (ra != rb) return ra < rb;
    if (a.status.role != b.status.role) return a.status.role < b.status.role;
    if (a.status.pid != b.status.pid) return a.status.pid < b.status.pid;
    return a.status.host < b.status.host;
  });
  if (test_) {
    snap.test = *test_;
    snap.test->age_s = std::chrono::duration<double>(now - test_received_).count();
  }
  return snap;
}

}  // namespace tdaher::nodes
