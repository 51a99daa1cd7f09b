#include "tdaher/nodes/replay_node.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/replay_service.h"
#include "tdaher/experiment/schedule.h"
#include "node_base.h"
#include "tdaher/nodes/sender_binding.h"
#include "tdaher/util/phase_clock.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// One replay node's loop: take from DDS, hand to the replay service, write what it makes to DDS.
class ReplayLoop : NodeBase {
 public:
  ReplayLoop(const NodeOptions& options, const std::string& run_dir, ReplayCounters& counters)
      : NodeBase(options, "replay"),
        service_(experiment::replay_parts(c_), sched_),
        check_{task_, static_cast<float>(experiment::ddpg_config(c_).max_u),
               experiment::reward_fn(task_, experiment::reward_type(c_))},
        rounds_(eval_rounds()),
        run_dir_(run_dir),
        counters_(counters),
        episodes_(participant_.reader<dds::Episode>()),
        requests_(participant_.reader<dds::BatchRequest>()),
        evals_(participant_.reader<dds::EvalResult>()),
        batches_(participant_.writer<dds::Batch>()),
        flow_(participant_.writer<dds::FlowControl>()),
        heartbeat_(participant_, o_.run, run_id_, "replay"),
        learner_("learner", [this](dds::WriterId w) { return requests_.writer_alive(w); }),
        eval_senders_("actor", [this](dds::WriterId w) { return evals_.writer_alive(w); }) {}

  void resume();
  void say_hello() const;
  void run();

 private:
  bool take_episodes();
  void accept(const dds::Episode& m, dds::WriterId from);
  void drop(const dds::Episode& m, const char* why);
  bool is_repeat(const dds::Episode& m, dds::WriterId from) const;
  void count_sequence(const dds::Episode& m, dds::WriterId from);
  bool take_requests_and_evals();
  bool send_normalizer_batch();
  bool send_training_batches();
  void fill();
  void report(bool changed);
  void fill_status(dds::NodeStatus& s, double dt);
  void checkpoint() const;

  experiment::ReplayService service_;
  const EpisodeCheck check_;
  EvalRounds rounds_;
  const std::string& run_dir_;
  ReplayCounters& counters_;
  std::int64_t inserted_before_ = 0;  // a resumed store's episodes
  dds::Reader<dds::Episode> episodes_;
  dds::Reader<dds::BatchRequest> requests_;
  dds::Reader<dds::EvalResult> evals_;
  dds::Writer<dds::Batch> batches_;
  dds::Writer<dds::FlowControl> flow_;
  Heartbeat heartbeat_;
  // Batch requests only from the learner's writer, eval results of actor i only from the writer
  // that sent actor i's first (nodes/sender_binding.h).
  SenderBinding learner_;
  SenderBindings eval_senders_;
  dds::Episode message_;
  experiment::ReplayBatch made_;  // what the service made; its buffers and batch_'s trade places
  dds::Batch batch_;
  // Per actor id: the writer its episodes come from and the episode_seq expected next from it.
  struct Sequence {
    dds::WriterId writer;
    std::uint64_t next;
  };
  std::map<std::uint32_t, Sequence> next_seq_;
  Clock::time_point start_ = Clock::now();
  bool all_seen_ = false;
  bool throttled_ = false;
  util::PhaseClock phases_;  // printed at the end with train.profile
  Clock::time_point last_flow_ = Clock::now() - 10s;
  std::int64_t inserted_at_status_ = 0;
};

void ReplayLoop::resume() {
  const std::string path = experiment::ReplayService::checkpoint_path(run_dir_);
  if (run_dir_.empty() || !std::filesystem::exists(path)) return;
  if (const std::string warning = service_.load_file(path); !warning.empty())
    std::fprintf(stderr, "replay: %s\n", warning.c_str());
  inserted_before_ = service_.store().inserted_episodes();
  if (o_.verbose) {
    std::fprintf(stderr, "replay: resumed from %s: %lld transitions, %d eval rounds, eps %.3g\n", path.c_str(),
                 static_cast<long long>(service_.store().size_transitions()), service_.rounds_observed(),
                 service_.epsilon());
  }
}

void ReplayLoop::say_hello() const {
  if (!o_.verbose) return;
  if (sched_.lockstep) {
    std::fprintf(stderr, "replay: run %s, %s domain %d, lockstep: %d actors x %d episodes per version, %d batches\n",
                 o_.run.c_str(), c_.dds.vendor.c_str(), c_.dds.domain_id, sched_.actors, sched_.rollouts_per_actor,
                 sched_.updates_per_version);
  } else {
    std::fprintf(stderr, "replay: run %s, %s domain %d, spi %.3g, min size %lld, error buffer %.3g\n", o_.run.c_str(),
                 c_.dds.vendor.c_str(), c_.dds.domain_id, sched_.samples_per_insert,
                 static_cast<long long>(sched_.min_replay_size), sched_.error_buffer);
  }
}

void ReplayLoop::drop(const dds::Episode& m, const char* why) {
  const auto n = ++counters_.drops.invalid;
  if (o_.verbose && (n <= 10 || n % 1000 == 0)) {
    std::fprintf(stderr, "replay: dropped episode %llu of actor %u (%lld dropped so far): %s\n",
                 static_cast<unsigned long long>(m.episode_seq), m.actor_id, static_cast<long long>(n), why);
  }
}

// An episode its actor's writer sent before: an episode_seq below the next expected from the same
// writer. A vendor delivers a reliable stream's samples again when it re-matches a writer (seen
// with Fast DDS after short leases expired under load: 1,136 episodes inserted of 100 sent). A
// restarted actor counts from 0 again, but with a new writer.
bool ReplayLoop::is_repeat(const dds::Episode& m, dds::WriterId from) const {
  const auto it = next_seq_.find(m.actor_id);
  return it != next_seq_.end() && it->second.writer == from && m.episode_seq < it->second.next;
}

// Episodes a reliable stream lost: an actor's episode_seq jumping past the next one. A new writer
// for the actor id (a restarted actor) starts its sequence afresh.
void ReplayLoop::count_sequence(const dds::Episode& m, dds::WriterId from) {
  const auto [it, first] = next_seq_.try_emplace(m.actor_id, Sequence{from, m.episode_seq});
  if (it->second.writer != from) it->second = {from, m.episode_seq};
  if (m.episode_seq > it->second.next) counters_.lost += static_cast<std::int64_t>(m.episode_seq - it->second.next);
  it->second.next = m.episode_seq + 1;
  if (first && !all_seen_ && static_cast<int>(next_seq_.size()) >= o_.expected_actors) {
    all_seen_ = true;
    if (o_.verbose) {
      std::fprintf(stderr, "replay: episodes from all %d actors after %.1f s (unix time %.3f)\n", o_.expected_actors,
                   std::chrono::duration<double>(Clock::now() - start_).count(), static_cast<double>(now_ns()) * 1e-9);
    }
  }
}

void ReplayLoop::accept(const dds::Episode& m, dds::WriterId from) {
  counters_.received++;
  if (!ours(m, counters_.drops, "an episode")) return;
  if (is_repeat(m, from)) {
    counters_.drops.unexpected++;
    const auto n = ++counters_.repeats;
    if (o_.verbose && (n <= 10 || n % 1000 == 0)) {
      std::fprintf(stderr, "replay: dropped episode %llu of actor %u: delivered again (%lld repeats so far)\n",
                   static_cast<unsigned long long>(m.episode_seq), m.actor_id, static_cast<long long>(n));
    }
    return;
  }
  try {
    const auto added = service_.add(to_replay_episode(m, o_.run, check_), {m.actor_id, m.policy_version, m.success});
    count_sequence(m, from);
    if (added == experiment::ReplayService::Added::kStale) counters_.stale++;
  } catch (const std::exception& ex) {
    drop(m, ex.what());
  }
}

// Episodes: validated, stored (lockstep: held for their cycle), counted.
bool ReplayLoop::take_episodes() {
  bool any = false;
  dds::WriterId from = 0;
  for (int i = 0; i < 256 && episodes_.take(message_, 0ms, from); ++i) {
    any = true;
    accept(message_, from);
  }
  return any;
}

// Credits from the learner; eval rounds, each moving eps (and, every checkpoint_every, a checkpoint).
bool ReplayLoop::take_requests_and_evals() {
  bool any = false;
  dds::WriterId from = 0;
  for (dds::BatchRequest r; requests_.take(r, 0ms, from);) {
    if (!ours(r, counters_.drops, "a batch request")) continue;
    // The learner never asks for more than dds.credits ahead; what the replay holds is capped
    // there too, so a re-grant after lost batches cannot pile up credits.
    if (r.credits == 0 || r.credits > static_cast<std::uint32_t>(c_.dds.credits)) {
      counters_.drops.unexpected++;
      continue;
    }
    if (!learner_.admit(from, counters_.drops.unexpected, "replay", "a batch request", o_.verbose)) continue;
    const std::int64_t grant = std::min<std::int64_t>(r.credits, c_.dds.credits - service_.credits());
    if (grant > 0) service_.grant(grant);
    counters_.credits += r.credits;
    any = true;
  }
  for (dds::EvalResult e; evals_.take(e, 0ms, from);) {
    if (!ours(e, counters_.drops, "an eval result")) continue;
    if (!rounds_.plausible(round_result(e))) {
      counters_.drops.unexpected++;
    } else if (eval_senders_[e.actor_id].admit(from, counters_.drops.unexpected, "replay", "an eval result",
                                               o_.verbose)) {
      rounds_.add(round_result(e));
    }
  }
  for (const auto& round : rounds_.take_complete()) {
    service_.observe(round.success_rate(), round.mean_return());
    if (sched_.checkpoint_after(service_.rounds_observed())) checkpoint();
  }
  return any;
}

// made_'s transitions into batch_ by swapping buffers, not copying them: made_ gets batch_'s old
// ones, of the same sizes, which the service fills next time without allocating.
void ReplayLoop::fill() {
  learner::TransitionBatch& t = made_.transitions;
  stamp(batch_);
  batch_.size = static_cast<std::uint32_t>(t.size);
  batch_.obs_dim = static_cast<std::uint32_t>(task_.obs_dim());
  batch_.goal_dim = static_cast<std::uint32_t>(service_.goal_input_dim());
  batch_.action_dim = envs::kActionDim;
  batch_.o.swap(t.o);
  batch_.g.swap(t.g);
  batch_.u.swap(t.u);
  batch_.o2.swap(t.o2);
  batch_.r.swap(t.r);
  batch_.epsilon = made_.epsilon;
}

// The normaliser batch of the fresh episodes, before any training batch that may hold them.
bool ReplayLoop::send_normalizer_batch() {
  if (!service_.has_fresh()) return false;
  phases_.time("sampling (normaliser batches)", [&] { service_.normalizer_batch(made_); });
  fill();
  batch_.kind = dds::BatchKind::kNormalizer;
  batch_.episodes = static_cast<std::uint32_t>(made_.episodes);
  batch_.successes = static_cast<std::uint32_t>(made_.successes);
  batch_.augmented = batch_.resampled = batch_.rejected = 0;
  if (phases_.time("batches out", [&] { return batches_.write(batch_); })) {
    service_.normalizer_batch_sent();
    counters_.norm_batches++;
  }
  return true;
}

// Training batches: one per credit, while the rate limiter (lockstep: the cycle) allows.
bool ReplayLoop::send_training_batches() {
  bool any = false;
  while (service_.may_sample()) {
    phases_.time("sampling (HER + TDA)", [&] { service_.next_batch(made_); });
    fill();
    batch_.kind = dds::BatchKind::kTraining;
    batch_.episodes = batch_.successes = 0;
    batch_.augmented = static_cast<std::uint32_t>(made_.augmented);
    batch_.resampled = static_cast<std::uint32_t>(made_.resampled);
    batch_.rejected = static_cast<std::uint32_t>(made_.rejected);
    if (!phases_.time("batches out", [&] { return batches_.write(batch_); })) break;  // the learner stopped reading
    service_.batch_sent();
    counters_.batches++;
    any = true;
    // Async: new episodes go to the normaliser before the batches sampled after them.
    if (!sched_.lockstep && episodes_.matched() > 0) break;
  }
  return any;
}

void ReplayLoop::fill_status(dds::NodeStatus& s, double dt) {
  s.state = throttled_ ? dds::NodeState::kThrottling : dds::NodeState::kRunning;
  const std::int64_t ins = counters_.inserted.load();
  s.episodes_per_s = dt > 0 && dt < 100 ? static_cast<double>(ins - inserted_at_status_) / dt : 0.0;
  s.env_steps_per_s = s.episodes_per_s * envs::kMaxEpisodeSteps;
  s.buffer_size = static_cast<std::uint64_t>(service_.store().size_transitions());
  s.epsilon = static_cast<float>(service_.epsilon());
  counters_.drops.fill(s);
  s.episodes = static_cast<std::uint64_t>(ins);
  inserted_at_status_ = ins;
}

// The actors' FlowControl at once when they must pause or may go on, and once a second (a
// reliable, transient-local topic: a late joiner gets the current one); NodeStatus once a second.
void ReplayLoop::report(bool changed) {
  if (changed || Clock::now() - last_flow_ > 1s) {
    dds::FlowControl f{{},
                       0,
                       !throttled_,
                       static_cast<std::uint64_t>(service_.limiter().inserts()),
                       static_cast<std::uint64_t>(service_.limiter().samples())};
    stamp(f);
    if (flow_.write(f)) last_flow_ = Clock::now();
  }
  heartbeat_.beat([&](dds::NodeStatus& s, double dt) { fill_status(s, dt); }, changed);
}

void ReplayLoop::checkpoint() const {
  if (!run_dir_.empty()) service_.save_file(experiment::ReplayService::checkpoint_path(run_dir_));
}

void ReplayLoop::run() {
  while (!stopping(o_)) {
    bool busy = phases_.time("episodes in", [&] { return take_episodes(); });
    busy |= phases_.time("requests", [&] { return take_requests_and_evals(); });
    const bool learner_matched = batches_.matched() > 0;
    if (learner_matched) {
      service_.start_cycle();  // lockstep: once the cycle's episodes are in
      busy |= send_normalizer_batch();
      busy |= send_training_batches();
    }
    counters_.inserted = service_.store().inserted_episodes() - inserted_before_;
    const bool was_throttled = throttled_;
    throttled_ = !service_.accepting_inserts();
    report(throttled_ != was_throttled);
    dds::WriterId from = 0;
    if (!busy && phases_.time("waiting", [&] { return episodes_.take(message_, 2ms, from); })) {
      phases_.time("episodes in", [&] { accept(message_, from); });  // woken by work without spinning
    }
  }
  phases_.time("checkpoint", [&] { checkpoint(); });
  if (c_.train.profile) {
    std::fprintf(stderr, "%s\n",
                 phases_.summary("replay", std::chrono::duration<double>(Clock::now() - start_).count()).c_str());
  }
  heartbeat_.stop([&](dds::NodeStatus& s, double dt) { fill_status(s, dt); });
  if (o_.verbose) {
    std::fprintf(stderr,
                 "replay: stopping; %lld episodes inserted from %zu actors, %lld lost (episode_seq gaps), "
                 "%lld repeats dropped, %s, "
                 "%lld batches served, ratio %.3g\n",
                 static_cast<long long>(counters_.inserted.load()), next_seq_.size(),
                 static_cast<long long>(counters_.lost.load()), static_cast<long long>(counters_.repeats.load()),
                 counters_.drops.text().c_str(), static_cast<long long>(counters_.batches.load()),
                 service_.limiter().ratio());
  }
}

}  // namespace

ReplayNode::ReplayNode(NodeOptions options, std::string run_dir, bool resume)
    : options_(std::move(options)), run_dir_(std::move(run_dir)), resume_(resume) {}

void ReplayNode::run() {
  ReplayLoop loop(options_, run_dir_, counters_);
  if (resume_) loop.resume();
  loop.say_hello();
  loop.run();
}

}  // namespace tdaher::nodes
