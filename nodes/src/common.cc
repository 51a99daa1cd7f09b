#include "tdaher/nodes/common.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <span>
#include <stdexcept>
#include <utility>

#include "tdaher/experiment/builders.h"
#include "tdaher/launch/supervisor.h"
#include "tdaher/learner/policy.h"

namespace tdaher::nodes {

std::string actor_identity(int first_id) { return "actor-" + std::to_string(first_id); }

dds::ParticipantOptions participant_options(const config::RunConfig& c, const std::string& run,
                                            const std::string& identity) {
  dds::ParticipantOptions o;
  if (c.dds.security.enabled) {
    if (c.dds.security.dir.empty()) {
      throw std::invalid_argument("dds.security.enabled needs dds.security.dir: the folder of `tdaher security init`");
    }
    if (identity.empty()) throw std::invalid_argument("dds.security: this participant has no identity");
    const std::filesystem::path dir = std::filesystem::absolute(c.dds.security.dir);
    const auto file = [&](const std::string& name) {
      const std::filesystem::path p = dir / name;
      if (!std::filesystem::exists(p)) {
        throw std::invalid_argument("dds.security: no " + p.string() + " (`tdaher security init --run " + run +
                                    " --out " + c.dds.security.dir + " --actors N` makes one per actor)");
      }
      return p.string();
    };
    o.security = {file("ca.pem"), file(identity + ".pem"), file(identity + ".key"), file("governance.p7s"),
                  file("permissions.p7s")};
    // The vendors only say "topic not found in allow rule" for files of another run: say which.
    std::ifstream granted(file("permissions.xml"));
    const std::string text((std::istreambuf_iterator<char>(granted)), std::istreambuf_iterator<char>());
    if (text.find("<topic>" + dds::topic_name<dds::NodeStatus>(run) + "</topic>") == std::string::npos) {
      throw std::invalid_argument("dds.security: the files in " + dir.string() + " are not for run '" + run +
                                  "' (its permissions.xml grants no topic of it): make them with `tdaher security init "
                                  "--run " + run + " --out DIR`, or give --run the name they were made for");
    }
  }
  o.vendor = dds::parse_vendor(c.dds.vendor);
  o.domain_id = c.dds.domain_id;
  o.run = run;
  o.profile = c.dds.profile;
  o.peers = c.dds.peers;
  o.interfaces = c.dds.interfaces;
  o.udp_only = c.dds.transport == "udp";
  o.max_message_size = static_cast<std::uint32_t>(c.dds.max_message_size);
  // Every weights sample of the run has this size: Fast DDS may then share it on one host.
  o.policy_weights_floats = static_cast<std::uint32_t>(learner::Policy::num_parameters(experiment::ddpg_config(c)));
  return o;
}

std::string network_exposure_problem(const config::RunConfig& c) {
  std::string off_host;
  for (const auto& p : c.dds.peers) off_host += (off_host.empty() ? "dds.peers " : ", ") + p;
  for (const auto& a : c.dds.interfaces) {
    if (a.rfind("127.", 0) != 0) off_host += (off_host.empty() ? "dds.interfaces " : ", ") + a;
  }
  if (off_host.empty() || c.dds.insecure || c.dds.security.enabled) return "";
  return off_host + " take this run off the host without DDS Security: anyone who reaches these addresses can "
         "read the run and write to it. Turn on dds.security (tdaher security init), or, on a network you control, "
         "set dds.insecure: true (docs/security.md)";
}

std::uint64_t default_run_id(const std::string& run) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char ch : run) h = (h ^ ch) * 1099511628211ull;
  return h == 0 ? 1 : h;
}

std::uint64_t new_run_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return id;
}

std::string run_id_text(std::uint64_t id) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(id));
  return buf;
}

std::uint64_t parse_run_id(const std::string& text) {
  const bool hex = !text.empty() && text.size() <= 16 &&
                   std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isxdigit(c) != 0; });
  const std::uint64_t id = hex ? std::stoull(text, nullptr, 16) : 0;
  if (id == 0) throw std::invalid_argument("run id '" + text + "' is not 1 to 16 hex digits other than 0");
  return id;
}

void Drops::fill(dds::NodeStatus& s) const {
  s.dropped = static_cast<std::uint64_t>(total());
  s.dropped_foreign = static_cast<std::uint64_t>(foreign.load());
  s.dropped_invalid = static_cast<std::uint64_t>(invalid.load());
  s.dropped_unexpected = static_cast<std::uint64_t>(unexpected.load());
}

std::string Drops::text() const {
  return std::to_string(total()) + " dropped (" + std::to_string(foreign.load()) + " of another run instance, " +
         std::to_string(invalid.load()) + " invalid, " + std::to_string(unexpected.load()) + " unexpected, " +
         std::to_string(unsent.load()) + " unsent)";
}

namespace {

void check_bound(const char* what, const std::vector<float>& values, float bound) {
  const auto it = std::find_if(values.begin(), values.end(), [&](float x) { return std::fabs(x) > bound; });
  if (it != values.end()) {
    throw std::invalid_argument(std::string("episode ") + what + " holds " + std::to_string(*it) + ", beyond +-" +
                                std::to_string(bound));
  }
}

// The return the episode's own goals give: sum over t of reward(ag[t+1], g[t]).
void check_return(const dds::Episode& m, const replay::RewardFn& reward) {
  const std::size_t T = m.steps, gd = m.goal_dim;
  std::vector<float> r(T);
  reward(std::span<const float>(m.ag).subspan(gd, T * gd), std::span<const float>(m.g).first(T * gd), r);
  double sum = 0;
  for (const float x : r) sum += x;
  if (std::fabs(sum - m.episode_return) > kReturnTolerance + 1e-3 * std::fabs(sum)) {
    throw std::invalid_argument("episode_return " + std::to_string(m.episode_return) + " disagrees with its goals' " +
                                std::to_string(sum));
  }
}

}  // namespace

replay::Episode to_replay_episode(const dds::Episode& m, const std::string& run, const EpisodeCheck& check) {
  if (m.run != run) throw std::invalid_argument("episode of run '" + m.run + "', expected '" + run + "'");
  const auto expect = [](const char* what, std::uint32_t got, int want) {
    if (got != static_cast<std::uint32_t>(want)) {
      throw std::invalid_argument(std::string("episode ") + what + " " + std::to_string(got) + ", expected " +
                                  std::to_string(want));
    }
  };
  expect("obs_dim", m.obs_dim, check.task.obs_dim());
  expect("goal_dim", m.goal_dim, envs::kGoalDim);
  expect("action_dim", m.action_dim, envs::kActionDim);
  expect("steps", m.steps, envs::kMaxEpisodeSteps);
  if (!std::isfinite(m.episode_return)) throw std::invalid_argument("episode_return is not finite");
  replay::Episode e{m.o, m.ag, m.g, m.u};
  replay::validate_episode({check.task.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps}, e);
  check_bound("o", m.o, kMaxAbsObservation);
  check_bound("ag", m.ag, kMaxAbsPosition);
  check_bound("g", m.g, kMaxAbsPosition);
  check_bound("u", m.u, check.max_u * (1.0f + 1e-6f));
  if (check.reward) check_return(m, check.reward);
  return e;
}

bool batch_fits(const dds::Batch& b, const BatchShape& shape) {
  const auto n = static_cast<std::size_t>(b.size);
  const auto obs = static_cast<std::size_t>(shape.obs_dim), goal = static_cast<std::size_t>(shape.goal_dim);
  const auto action = static_cast<std::size_t>(shape.action_dim);
  // A kind outside the IDL's fails here: it is neither branch's.
  const bool counts_ok =
      b.kind == dds::BatchKind::kNormalizer
          ? n == std::size_t{b.episodes} * static_cast<std::size_t>(shape.steps_per_episode) && b.successes <= b.episodes
          : b.kind == dds::BatchKind::kTraining && b.episodes == 0 && b.successes == 0 && b.augmented <= b.size;
  const bool size_ok = b.kind == dds::BatchKind::kNormalizer || b.size == static_cast<std::uint32_t>(shape.batch_size);
  return counts_ok && size_ok && n > 0 && b.obs_dim == obs && b.goal_dim == goal && b.action_dim == action &&
         b.o.size() == n * obs && b.g.size() == n * goal && b.u.size() == n * action && b.o2.size() == b.o.size() &&
         b.r.size() == n && all_finite(b.o) && all_finite(b.g) && all_finite(b.u) && all_finite(b.o2) &&
         all_finite(b.r) && std::isfinite(b.epsilon);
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

bool stopping(const NodeOptions& o) { return o.stop && o.stop->load(); }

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
  beat([&](dds::NodeStatus& s, double dt) {
    fill(s, dt);
    s.state = dds::NodeState::kStopping;
  }, true);
}

int eval_actors(const experiment::NodeSchedule& schedule, int actors) {
  return schedule.lockstep ? schedule.actors : std::min(actors, schedule.actors);
}

bool EvalRounds::plausible(const dds::EvalResult& r, std::uint32_t newest_version) const {
  return r.actor_id < static_cast<std::uint32_t>(expected_) && r.policy_version <= newest_version &&
         r.success_rate >= 0.0f && r.success_rate <= 1.0f && std::isfinite(r.mean_return) && r.episodes <= 100000;
}

bool EvalRounds::add(const dds::EvalResult& r, std::uint32_t newest_version) {
  if (!plausible(r, newest_version)) return false;
  const int k = static_cast<int>(r.policy_version / static_cast<std::uint32_t>(per_));
  if (k < next_ || r.episodes == 0) return true;
  auto& seen = seen_[k];
  if (std::find(seen.begin(), seen.end(), r.actor_id) != seen.end()) return true;  // a restarted actor's repeat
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
  return true;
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
