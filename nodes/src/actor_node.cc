#include "tdaher/nodes/actor_node.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tdaher/experiment/actor_loop.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"
#include "node_base.h"
#include "tdaher/learner/policy.h"
#include "tdaher/nodes/loop_watchdog.h"
#include "tdaher/nodes/sender_binding.h"
#include "tdaher/util/phase_clock.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Ends an actor whose weights can no longer come (a stuck reader, a hung vendor call), saying why,
// with kExitWeightsReaderStuck so that a fresh one is started. _exit(), not exit(): the stuck
// reader's deletion, or the hung call's thread, would never let it end.
[[noreturn]] void exit_to_be_restarted(const char* why) {
  std::fprintf(stderr, "actor: %s; exiting (code %d) to be restarted\n", why, kExitWeightsReaderStuck);
  std::fflush(stderr);
  ::_exit(kExitWeightsReaderStuck);
}

// One actor process: its worker threads each run an experiment::ActorLoop; this thread takes the
// weights (checked, then offered to the workers) and the replay's flow control from DDS.
class ActorProcess : NodeBase {
 public:
  ActorProcess(const NodeOptions& options, int first_id, int count, ActorCounters& counters)
      : NodeBase(options, "actor"),
        dc_(experiment::ddpg_config(c_)),
        first_id_(first_id),
        count_(count),
        counters_(counters),
        episodes_(participant_.writer<dds::Episode>()),
        evals_(participant_.writer<dds::EvalResult>()),
        heartbeat_(participant_, o_.run, run_id_, "actor"),
        weights_(participant_.reader<dds::PolicyWeights>()),
        flow_(participant_.reader<dds::FlowControl>()),
        learner_(
            "learner", [this](dds::WriterId w) { return weights_.writer_alive(w); }, dds::kWeightsLivelinessLease),
        replay_("replay", [this](dds::WriterId w) { return flow_.writer_alive(w); }),
        sim_warnings_(static_cast<std::size_t>(count)),
        phases_(static_cast<std::size_t>(count)) {}

  void run();

 private:
  void worker(int id);
  std::uint64_t seed_of(int id) const;
  void publish_episode(int id, std::uint64_t seq, std::uint32_t version, actor::EpisodeResult e);
  void publish_eval(const experiment::EvalReport& report);
  void take_weights();
  void adopt_waiting_weights();
  void exit_if_weights_reader_is_stuck();
  void log_a_long_silence();
  void take_flow_control();
  // A paused worker sleeps until this thread sees what it waits for change (the replay's flow
  // control, new weights) or `timeout` passes, instead of polling: on a host whose cores the
  // learner shares, eight actors' wake-ups every 2 ms took cores from it. (Not from a DDS
  // listener on FlowControl: with one, Fast DDS runs stalled and delivered episodes several times.)
  std::uint64_t wake_generation();
  void wake();
  void wait_for_wake(std::uint64_t seen, std::chrono::milliseconds timeout);
  void report();
  void fill_status(dds::NodeStatus& s, double dt);

  const learner::DdpgConfig dc_;
  const int first_id_, count_;
  ActorCounters& counters_;
  dds::Writer<dds::Episode> episodes_;
  dds::Writer<dds::EvalResult> evals_;
  Heartbeat heartbeat_;
  dds::Reader<dds::PolicyWeights> weights_;
  dds::Reader<dds::FlowControl> flow_;
  experiment::NewestPolicy newest_;
  // The learner's weights writer (the first whose weights passed every check) and the replay's
  // flow control writer. Weights of another writer wait in one slot (those of the writer first
  // seen last: a restarted learner's rather than one that has been writing all along) until the
  // learner's is gone.
  SenderBinding learner_, replay_;
  struct Waiting {
    dds::WriterId writer;
    std::chrono::steady_clock::time_point first_seen;  // when that writer's first weights came
    dds::PolicyWeights weights;
  };
  std::optional<Waiting> waiting_;
  int refused_successors_ = 0;
  Clock::time_point last_weights_sample_ = Clock::now();  // any sample the weights reader took
  bool silence_logged_ = false;                           // log_a_long_silence() spoke since that sample
  // Async: paused until the replay's first FlowControl lets episodes in. Actors that ran before
  // it spoke flooded a resumed run (whose restored limiter wants samples first) with episodes
  // the learner counted toward its budget without a single update (issue 35).
  std::atomic<bool> throttled_{!sched_.lockstep};
  std::mutex wake_mu_;
  std::condition_variable wake_cv_;
  std::uint64_t wake_generation_ = 0;  // guarded by wake_mu_
  std::atomic<std::uint32_t> lag_{0};
  std::vector<std::atomic<std::int64_t>> sim_warnings_;  // per worker: its env's MuJoCo warnings
  std::int64_t sim_warnings_reported_ = 0;
  std::vector<util::PhaseClock> phases_;  // per worker thread; printed at the end with train.profile
  const Clock::time_point start_ = Clock::now();
  std::int64_t episodes_at_status_ = 0;
};

// Lockstep: worker i is the in-process trainer's worker i (same seed stream). Async: seeded by the
// run seed, actor id and pid, so a restarted actor does not replay its episodes.
std::uint64_t ActorProcess::seed_of(int id) const {
  const auto i = static_cast<std::uint64_t>(id);
  if (sched_.lockstep) return experiment::stream_seed(c_.seed, experiment::kWorkerStreams + i);
  return experiment::stream_seed(c_.seed ^ (static_cast<std::uint64_t>(::getpid()) << 20), i);
}

void ActorProcess::publish_episode(int id, std::uint64_t seq, std::uint32_t version, actor::EpisodeResult e) {
  dds::Episode m;
  stamp(m);
  m.actor_id = static_cast<std::uint32_t>(id);
  m.episode_seq = seq;
  m.policy_version = version;
  m.obs_dim = static_cast<std::uint32_t>(task_.obs_dim());
  m.goal_dim = envs::kGoalDim;
  m.action_dim = envs::kActionDim;
  m.steps = envs::kMaxEpisodeSteps;
  m.o = std::move(e.episode.o);
  m.ag = std::move(e.episode.ag);
  m.g = std::move(e.episode.g);
  m.u = std::move(e.episode.u);
  m.success = e.success;
  m.episode_return = static_cast<float>(e.episode_return);
  if (episodes_.write(m)) {
    counters_.episodes++;
    counters_.env_steps += envs::kMaxEpisodeSteps;
  } else {
    counters_.drops.unsent++;
  }
}

void ActorProcess::publish_eval(const experiment::EvalReport& report) {
  dds::EvalResult r{{},
                    0,
                    static_cast<std::uint32_t>(report.actor_id),
                    report.policy_version,
                    static_cast<std::uint32_t>(report.episodes),
                    static_cast<float>(report.success_rate()),
                    static_cast<float>(report.mean_return())};
  stamp(r);
  // Lockstep: the replay waits for every result (with the learner: 2 readers); async: best effort.
  (void)evals_.wait_for_matched(sched_.lockstep ? 2 : 1, sched_.lockstep ? 10s : 2s);
  if (evals_.write(r))
    counters_.evals++;
  else
    counters_.drops.unsent++;
}

void ActorProcess::worker(int id) {
  experiment::ActorLoop loop(c_, sched_, id, seed_of(id), o_.verbose);
  const auto stop = [&] { return stopping(o_); };
  const auto eval_sink = [&](const experiment::EvalReport& r) { publish_eval(r); };
  experiment::ActorSinks sinks{[&](int actor, std::uint64_t seq, std::uint32_t version, actor::EpisodeResult e) {
                                 publish_episode(actor, seq, version, std::move(e));
                               },
                               eval_sink,
                               {}};
  // Async with dds.eval background: the test episodes on a thread of their own (its own env,
  // seeded from this worker's seed); exploring pauses while a round waits behind a running one,
  // so the tests can lag by one round but not more.
  std::optional<experiment::BackgroundEvaluator> evaluator;
  if (!sched_.lockstep && c_.dds.eval == "background" && loop.evaluates_rounds()) {
    evaluator.emplace(c_, sched_, id, experiment::stream_seed(seed_of(id), 1), eval_sink, stop);
    sinks.round = [&](std::shared_ptr<const experiment::PolicyWeights> w) { evaluator->submit(std::move(w)); };
  }
  util::PhaseClock& phases = phases_[static_cast<std::size_t>(id - first_id_)];
  while (!stopping(o_)) {
    const std::uint64_t seen = wake_generation();
    const bool paused = throttled_.load() || (evaluator && evaluator->pending() > 1);
    // An episode step, with its policy forward pass, and the publishing of an episode it ends.
    if (!phases.time("episodes (env, policy, publishing)",
                     [&] { return loop.step(newest_.get(), paused, sinks, stop); })) {
      phases.time("waiting (weights, the rate limiter)", [&] {
        if (sched_.lockstep)
          std::this_thread::sleep_for(1ms);
        else
          wait_for_wake(seen, 50ms);
      });
    }
    lag_ = loop.lag();
    sim_warnings_[static_cast<std::size_t>(id - first_id_)] = loop.worker().env().sim_warnings();
  }
}

// Weights only of this run instance, only from the learner's writer, versions only forward (a
// restarted learner resumes above every version it published); unusable ones (wrong size,
// NaN/Inf, a stddev <= 0) never reach the workers: they keep the policy they have. The learner's
// writer is the first that sent weights which passed; another writer's weights are kept aside
// until that one is gone (a restarted learner's writer is a new one: the old one goes when its
// process ends, or 2 s after a crash, its liveliness lease on the weights topic), so that a
// participant which copied the run id cannot take over a live learner's actors; and only if it
// first wrote after the learner's last sign of life, so that one which was writing all along
// cannot take over either when the learner's lease lapses for a moment (a loaded host). With
// dds.security only the learner's certificate may write weights at all.
void ActorProcess::take_weights() {
  adopt_waiting_weights();
  dds::PolicyWeights w;
  dds::WriterId from = 0;
  if (!weights_.take(w, 50ms, from)) return;
  last_weights_sample_ = Clock::now();
  silence_logged_ = false;
  if (!ours(w, counters_.drops, "weights")) return;
  const auto newest = newest_.get();
  std::string problem = learner::policy_parameters_problem(dc_, w.params);
  std::atomic<std::int64_t>* reason = &counters_.drops.invalid;
  if (problem.empty() && newest && w.version <= newest->version) {
    problem = "not newer than version " + std::to_string(newest->version);
    reason = &counters_.drops.unexpected;
  }
  const auto verdict = problem.empty() ? learner_.judge(from) : SenderBinding::Verdict::kOther;
  if (problem.empty() && verdict == SenderBinding::Verdict::kOther) {
    problem = learner_.why() + " (kept aside until that one is gone)";
    reason = &counters_.drops.unexpected;
    const auto first_seen = learner_.first_seen(from);
    if (!waiting_ || waiting_->writer == from || first_seen > waiting_->first_seen) {
      waiting_.emplace(Waiting{from, first_seen, std::move(w)});  // w.version stays readable below
    }
  }
  if (!problem.empty()) {
    const auto n = ++*reason;
    if (n <= 10 && o_.verbose) {
      std::fprintf(stderr, "actor: dropped weights version %u (%lld dropped so far): %s\n", w.version,
                   static_cast<long long>(counters_.drops.total()), problem.c_str());
    }
    return;
  }
  if (verdict == SenderBinding::Verdict::kSuccessor && o_.verbose) {
    std::fprintf(stderr, "actor: the learner's weights writer is gone; following its successor from version %u\n",
                 w.version);
  }
  newest_.offer({w.version, std::move(w.params)});
  wake();
}

// Once the learner's writer is gone, the weights kept aside from a writer that is still there
// and first wrote after the learner's last sign of life (at most a lease before this thread last
// saw it alive) are the restarted learner's.
void ActorProcess::adopt_waiting_weights() {
  if (!learner_.bound() || learner_.bound_alive() || !waiting_) return;
  auto [writer, first_seen, w] = std::move(*waiting_);
  waiting_.reset();
  const auto newest = newest_.get();
  if (!weights_.writer_alive(writer) || (newest && w.version <= newest->version)) return;
  if (!learner_.may_succeed(writer)) {
    if (++refused_successors_ <= 10 && o_.verbose) {
      std::fprintf(stderr,
                   "actor: the learner's weights writer is not alive; not following weights version %u of a "
                   "writer that wrote while the learner lived\n",
                   w.version);
    }
    return;
  }
  if (o_.verbose)
    std::fprintf(stderr, "actor: the learner's weights writer is gone; following its successor from version %u\n",
                 w.version);
  learner_.bind(writer);
  newest_.offer({w.version, std::move(w.params)});
  wake();
}

// Fast DDS 2.9's data-sharing reader can spin on one slot of a dead writer's pool for good
// (eProsima/Fast-DDS#6490): it then delivers nothing from any writer, a restarted learner's
// included, and deleting it never returns. So once the learner's writer is gone, a matched writer
// is there (a successor, whose weights come at once: transient-local) and yet no sample at all
// came for dds.weights_timeout, this process ends without cleaning up, and a new one, whose new
// reader takes the successor's weights, is started in its place. No writer matched: nothing to
// wait for but the successor, so no restart.
//
// A second matched writer while the bound one still looks alive: a restarted learner's, whose
// first weights would be taken (and kept aside) at once; so nothing at all for
// dds.weights_timeout is a stuck reader too, one that may go on seeing the dead learner's writer
// alive (the Restarts test's actors stayed silent for 120 s after the learner's kill, session 32).
void ActorProcess::exit_if_weights_reader_is_stuck() {
  if (sched_.lockstep || c_.dds.weights_timeout <= 0 || !learner_.bound()) return;
  const Clock::time_point now = Clock::now();
  if (std::chrono::duration<double>(now - last_weights_sample_).count() < c_.dds.weights_timeout) return;
  const std::size_t matched = weights_.matched();
  if (matched == 0) return;
  const Clock::time_point since =
      matched > 1 ? last_weights_sample_ : std::max(learner_.bound_seen_alive(), last_weights_sample_);
  const std::chrono::duration<double> quiet = now - since;
  if (quiet.count() < c_.dds.weights_timeout) return;
  char why[256];
  std::snprintf(why, sizeof why,
                "the weights reader took nothing for %.0f s since %s, while %zu weights writer(s) are matched: it is "
                "stuck (Fast DDS data-sharing, docs/distributed.md)",
                quiet.count(), matched > 1 ? "its last sample" : "the learner's writer was last alive", matched);
  exit_to_be_restarted(why);
}

// A learner publishes weights every cycle: a bound learner's writer silent for kLongSilence is
// worth one line in the log, saying what this reader sees then (is that writer alive, how many
// writers are matched, weights kept aside), so that a run whose actors stop following their
// learner (a restart the Restarts test saw go unfollowed, session 32) says why.
void ActorProcess::log_a_long_silence() {
  constexpr std::chrono::seconds kLongSilence{10};
  if (silence_logged_ || !o_.verbose || !learner_.bound() || Clock::now() - last_weights_sample_ < kLongSilence) return;
  silence_logged_ = true;
  std::fprintf(stderr,
               "actor: no weights sample for %.0f s; the learner's writer is %s to this reader, %zu weights writer(s) "
               "matched, %s\n",
               std::chrono::duration<double>(Clock::now() - last_weights_sample_).count(),
               weights_.writer_alive(*learner_.bound()) ? "alive" : "not alive", weights_.matched(),
               waiting_ ? ("weights version " + std::to_string(waiting_->weights.version) + " kept aside").c_str()
                        : "none kept aside");
}

void ActorProcess::take_flow_control() {
  bool changed = false;
  dds::WriterId from = 0;
  for (dds::FlowControl f; flow_.take(f, 0ms, from);) {
    if (!ours(f, counters_.drops, "flow control")) continue;
    if (!replay_.admit(from, counters_.drops.unexpected, "actor", "flow control", o_.verbose)) continue;
    changed |= throttled_.exchange(!f.accept_episodes) != !f.accept_episodes;
  }
  if (changed) wake();
}

std::uint64_t ActorProcess::wake_generation() {
  const std::lock_guard<std::mutex> lock(wake_mu_);
  return wake_generation_;
}

void ActorProcess::wake() {
  {
    const std::lock_guard<std::mutex> lock(wake_mu_);
    ++wake_generation_;
  }
  wake_cv_.notify_all();
}

void ActorProcess::wait_for_wake(std::uint64_t seen, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(wake_mu_);
  wake_cv_.wait_for(lock, timeout, [&] { return wake_generation_ != seen; });
}

void ActorProcess::fill_status(dds::NodeStatus& s, double dt) {
  s.actor_id = first_id_;
  s.actor_workers = static_cast<std::uint32_t>(count_);
  s.state = throttled_ ? dds::NodeState::kPaused : dds::NodeState::kRunning;
  const std::int64_t n = counters_.episodes.load();
  s.episodes_per_s = static_cast<double>(n - episodes_at_status_) / dt;
  s.env_steps_per_s = s.episodes_per_s * envs::kMaxEpisodeSteps;
  const auto newest = newest_.get();
  s.weight_version = newest ? newest->version : 0;
  s.policy_lag = lag_;
  counters_.drops.fill(s);
  s.episodes = static_cast<std::uint64_t>(n);
  episodes_at_status_ = n;
  // An unstable simulation says so: in the status, and on stderr (the node's log) as it grows.
  std::int64_t warnings = 0;
  for (const auto& w : sim_warnings_) warnings += w.load();
  s.sim_warnings = static_cast<std::uint64_t>(warnings);
  if (warnings > sim_warnings_reported_) {
    std::fprintf(stderr, "actor: warning: MuJoCo reported %lld simulation warnings in the last %.1f s (%lld in all)\n",
                 static_cast<long long>(warnings - sim_warnings_reported_), dt, static_cast<long long>(warnings));
    sim_warnings_reported_ = warnings;
  }
}

// The replay's flow control, and this node's NodeStatus once a second.
void ActorProcess::report() {
  take_flow_control();
  heartbeat_.beat([&](dds::NodeStatus& s, double dt) { fill_status(s, dt); });
}

void ActorProcess::run() {
  // Episodes are volatile: publish only once the replay is matched. Until then the monitor lists
  // this process as starting (a restarted actor that no replay matches is seen, not hidden).
  const auto starting = [&](dds::NodeStatus& s, double dt) {
    fill_status(s, dt);
    s.state = dds::NodeState::kStarting;
  };
  heartbeat_.beat(starting, /*now=*/true);
  const auto waiting_since = Clock::now();
  bool said_waiting = false;
  while (!stopping(o_) && !episodes_.wait_for_matched(1, 200ms)) {
    heartbeat_.beat(starting);
    if (!said_waiting && Clock::now() - waiting_since > 10s) {
      std::fprintf(stderr, "actor: no replay of run %s matched in 10 s; still waiting for one\n", o_.run.c_str());
      said_waiting = true;
    }
  }
  phases_.front().add("starting (until a replay matched)",
                      std::chrono::duration<double>(Clock::now() - start_).count());
  std::vector<std::thread> threads;
  for (int i = 0; i < count_; ++i) threads.emplace_back([this, id = first_id_ + i] { worker(id); });
  if (o_.verbose) {
    std::fprintf(stderr, "actor: run %s, %d workers (ids %d..%d)\n", o_.run.c_str(), count_, first_id_,
                 first_id_ + count_ - 1);
  }
  // A DDS call of this loop that never returns (a reader stuck inside the vendor, which then
  // holds take() or the calls that ask after writers) stops everything above; this thread ends
  // the process then, as exit_if_weights_reader_is_stuck() would, so that a fresh one is started.
  std::optional<LoopWatchdog> watchdog;
  if (!sched_.lockstep && c_.dds.weights_timeout > 0) {
    watchdog.emplace(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(c_.dds.weights_timeout)),
                     [](double still) {
                       char why[128];
                       std::snprintf(why, sizeof why,
                                     "this process's DDS loop has not come round for %.0f s (a vendor call that "
                                     "does not return)",
                                     still);
                       exit_to_be_restarted(why);
                     });
  }
  while (!stopping(o_)) {
    if (watchdog) watchdog->beat();
    take_weights();
    log_a_long_silence();
    exit_if_weights_reader_is_stuck();
    report();
  }
  watchdog.reset();
  for (auto& t : threads) t.join();
  heartbeat_.stop([&](dds::NodeStatus& s, double dt) { fill_status(s, dt); });
  if (c_.train.profile) {  // the workers' parts summed (one worker per actor process by default)
    util::PhaseClock all;
    for (const util::PhaseClock& p : phases_) all.merge(p);
    const std::string who = count_ == 1 ? "actor-" + std::to_string(first_id_)
                                        : "actors " + std::to_string(first_id_) + ".." +
                                              std::to_string(first_id_ + count_ - 1) + " (summed over their threads)";
    std::fprintf(stderr, "%s\n",
                 all.summary(who, std::chrono::duration<double>(Clock::now() - start_).count()).c_str());
  }
  if (o_.verbose) {
    std::fprintf(stderr, "actor: stopping; %lld episodes, %lld evals, %s\n",
                 static_cast<long long>(counters_.episodes.load()), static_cast<long long>(counters_.evals.load()),
                 counters_.drops.text().c_str());
  }
}

}  // namespace

ActorNode::ActorNode(NodeOptions options, int first_id, int count)
    : options_(std::move(options)), first_id_(first_id), count_(count) {}

void ActorNode::run() {
  const experiment::NodeSchedule sched = experiment::node_schedule(options_.config);
  if (sched.lockstep && (first_id_ < 0 || first_id_ + count_ > sched.actors)) {
    throw std::invalid_argument("dds.schedule lockstep: actor ids " + std::to_string(first_id_) + ".." +
                                std::to_string(first_id_ + count_ - 1) + " are outside 0.." +
                                std::to_string(sched.actors - 1) +
                                " (train.n_actors = " + std::to_string(sched.actors) + ")");
  }
  ActorProcess(options_, first_id_, count_, counters_).run();
}

}  // namespace tdaher::nodes
