#include "tdaher/nodes/replay_node.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <thread>
#include <utility>

#include "tdaher/experiment/batch_source.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/replay/her_sampler.h"
#include "tdaher/replay/rate_limiter.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

void size_batch(dds::Batch& b, int n, const envs::TaskSpec& task, int goal_dim, std::vector<float>& ag2) {
  const auto N = static_cast<std::size_t>(n);
  b.size = static_cast<std::uint32_t>(n);
  b.obs_dim = static_cast<std::uint32_t>(task.obs_dim());
  b.goal_dim = static_cast<std::uint32_t>(goal_dim);
  b.action_dim = envs::kActionDim;
  b.o.resize(N * task.obs_dim());
  b.o2.resize(N * task.obs_dim());
  b.g.resize(N * static_cast<std::size_t>(goal_dim));
  b.u.resize(N * envs::kActionDim);
  b.r.resize(N);
  ag2.resize(N * envs::kGoalDim);
}

// Lockstep: the episodes of weights version v, per actor id, until every actor's are in.
struct LockstepCycles {
  std::uint32_t version = 0;  // the cycle being collected or served
  int batches_left = 0;       // of this cycle's training batches; 0 while collecting
  std::map<std::uint32_t, std::map<std::uint32_t, std::vector<std::pair<replay::Episode, bool>>>> pending;

  bool complete(const experiment::NodeSchedule& s) const {
    const auto it = pending.find(version);
    if (it == pending.end() || it->second.size() != static_cast<std::size_t>(s.actors)) return false;
    for (const auto& [actor, eps] : it->second) {
      if (eps.size() < static_cast<std::size_t>(s.rollouts_per_actor)) return false;
    }
    return true;
  }
};

// RUN_DIR/checkpoints/replay.bin: magic, version, the rate limiter's counts, the eval metrics the
// participation schedule observed (replayed into a fresh schedule on load: exact for every
// schedule), then the episode store.
constexpr std::array<char, 8> kReplayMagic{'T', 'D', 'A', 'H', 'R', 'P', 'L', 'Y'};
constexpr std::int64_t kReplayVersion = 1;

struct ReplayState {
  std::int64_t inserts = 0, samples = 0;
  std::vector<double> metrics;
};

std::filesystem::path replay_checkpoint(const std::string& run_dir) {
  return std::filesystem::path(run_dir) / "checkpoints" / "replay.bin";
}

void save_replay(const std::string& run_dir, const ReplayState& s, const replay::EpisodeStore& store) {
  const auto path = replay_checkpoint(run_dir);
  std::filesystem::create_directories(path.parent_path());
  experiment::write_file_atomically(path.string(), [&](std::ostream& out) {
    const std::array<std::int64_t, 4> head{kReplayVersion, s.inserts, s.samples, static_cast<std::int64_t>(s.metrics.size())};
    out.write(kReplayMagic.data(), kReplayMagic.size());
    out.write(reinterpret_cast<const char*>(head.data()), sizeof(head));
    out.write(reinterpret_cast<const char*>(s.metrics.data()), static_cast<std::streamsize>(s.metrics.size() * sizeof(double)));
    store.save(out);
  });
}

ReplayState load_replay(const std::string& run_dir, replay::EpisodeStore& store) {
  const auto path = replay_checkpoint(run_dir);
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> magic{};
  std::array<std::int64_t, 4> head{};
  in.read(magic.data(), magic.size());
  in.read(reinterpret_cast<char*>(head.data()), sizeof(head));
  if (!in || magic != kReplayMagic || head[0] != kReplayVersion || head[3] < 0 || head[3] > (1 << 24)) {
    throw std::runtime_error(path.string() + " is not a TDAHER replay checkpoint (version 1)");
  }
  ReplayState s{head[1], head[2], std::vector<double>(static_cast<std::size_t>(head[3]))};
  in.read(reinterpret_cast<char*>(s.metrics.data()), static_cast<std::streamsize>(s.metrics.size() * sizeof(double)));
  if (!in) throw std::runtime_error(path.string() + " is cut short");
  store.load(in);
  return s;
}

}  // namespace

ReplayNode::ReplayNode(NodeOptions options, std::string run_dir, bool resume)
    : options_(std::move(options)), run_dir_(std::move(run_dir)), resume_(resume) {}

void ReplayNode::run() {
  const config::RunConfig& c = options_.config;
  const envs::TaskSpec& task = experiment::require_task(c.task);
  const experiment::NodeSchedule sched = experiment::node_schedule(c);
  const replay::EpisodeShape shape{task.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps};
  replay::EpisodeStore store(shape, c.replay.capacity);
  experiment::BatchSource source(c);
  const int goal_dim = source.goal_input_dim();
  replay::RateLimiter limiter(sched.samples_per_insert, sched.min_replay_size, sched.error_buffer);
  // The in-process trainer's streams: in lockstep the same draws in the same order.
  std::mt19937_64 rng(experiment::stream_seed(c.seed, experiment::kSamplerStream));
  std::mt19937_64 augment_rng(experiment::stream_seed(c.seed, experiment::kAugmentStream));
  auto schedule = c.tda.enabled ? experiment::make_schedule(c.tda) : nullptr;
  EvalRounds rounds(sched.versions_per_eval, sched.lockstep ? sched.actors : options_.expected_actors);
  int rounds_observed = 0;
  LockstepCycles cycles;
  ReplayState state;  // what a checkpoint holds beside the store
  if (resume_ && !run_dir_.empty() && std::filesystem::exists(replay_checkpoint(run_dir_))) {
    state = load_replay(run_dir_, store);
    limiter.inserted(state.inserts);
    limiter.sampled(state.samples);
    for (const double m : state.metrics) {
      if (schedule) schedule->observe(m);
    }
    rounds_observed = static_cast<int>(state.metrics.size());
    if (options_.verbose) {
      std::fprintf(stderr, "replay: resumed from %s: %lld transitions, %d eval rounds, eps %.3g\n",
                   replay_checkpoint(run_dir_).c_str(), static_cast<long long>(store.size_transitions()),
                   rounds_observed, schedule ? schedule->epsilon() : 0.0);
    }
  }
  const auto checkpoint = [&] {
    if (run_dir_.empty()) return;
    state.inserts = limiter.inserts();
    state.samples = limiter.samples();
    save_replay(run_dir_, state, store);
  };

  dds::Participant participant(participant_options(c, options_.run));
  auto episodes = participant.reader<dds::Episode>();
  auto requests = participant.reader<dds::BatchRequest>();
  auto evals = participant.reader<dds::EvalResult>();
  auto batches = participant.writer<dds::Batch>();
  auto status_writer = participant.writer<dds::NodeStatus>();
  if (options_.verbose) {
    if (sched.lockstep) {
      std::fprintf(stderr, "replay: run %s, %s domain %d, lockstep: %d actors x %d episodes per version, %d batches\n",
                   options_.run.c_str(), c.dds.vendor.c_str(), c.dds.domain_id, sched.actors,
                   sched.rollouts_per_actor, sched.updates_per_version);
    } else {
      std::fprintf(stderr, "replay: run %s, %s domain %d, spi %.3g, min size %lld, error buffer %.3g\n",
                   options_.run.c_str(), c.dds.vendor.c_str(), c.dds.domain_id, sched.samples_per_insert,
                   static_cast<long long>(sched.min_replay_size), sched.error_buffer);
    }
  }

  std::vector<replay::Episode> fresh;  // inserted, not yet sent to the learner's normaliser
  std::uint32_t fresh_successes = 0;   // of those, episodes that ended in success
  dds::Episode message;
  dds::BatchRequest request;
  dds::EvalResult eval;
  dds::Batch batch;
  std::vector<float> ag2;
  std::int64_t credits = 0;
  std::uint64_t request_seq = 0;
  std::int64_t norm_steps_sent = 0;
  bool throttled = false;
  auto last_status = Clock::now() - 10s;
  std::int64_t inserted_at_status = 0;
  const int B = c.train.batch_size;

  const auto publish_status = [&] {
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_status).count();
    dds::NodeStatus s = status_of_this_node(options_.run, "replay");
    s.state = throttled ? "throttled" : "serving";
    const std::int64_t ins = counters_.inserted.load();
    s.episodes_per_s = dt > 0 && dt < 100 ? static_cast<double>(ins - inserted_at_status) / dt : 0.0;
    s.env_steps_per_s = s.episodes_per_s * envs::kMaxEpisodeSteps;
    s.buffer_size = static_cast<std::uint64_t>(store.size_transitions());
    s.epsilon = schedule ? static_cast<float>(schedule->epsilon()) : 0.0f;
    s.dropped = static_cast<std::uint64_t>(counters_.dropped.load());
    s.episodes = static_cast<std::uint64_t>(ins);
    (void)status_writer.write(s);  // best effort
    inserted_at_status = ins;
    last_status = now;
  };

  const auto drop = [&](const dds::Episode& m, const char* why) {
    const auto n = ++counters_.dropped;
    if (options_.verbose && (n <= 10 || n % 1000 == 0)) {
      std::fprintf(stderr, "replay: dropped episode %llu of actor %u (%lld dropped so far): %s\n",
                   static_cast<unsigned long long>(m.episode_seq), m.actor_id, static_cast<long long>(n), why);
    }
  };
  // Lockstep: held until every actor's episodes of its version are in (insert_cycle).
  const auto hold = [&](const dds::Episode& m, replay::Episode e) {
    if (m.actor_id >= static_cast<std::uint32_t>(sched.actors)) {
      drop(m, ("actor id out of range: lockstep runs train.n_actors = " + std::to_string(sched.actors) + " workers").c_str());
      return;
    }
    if (m.policy_version < cycles.version || (m.policy_version == cycles.version && cycles.batches_left > 0)) {
      counters_.stale++;  // a cycle already inserted (e.g. a restarted actor's repeat)
      return;
    }
    auto& mine = cycles.pending[m.policy_version][m.actor_id];
    if (mine.size() < static_cast<std::size_t>(sched.rollouts_per_actor)) mine.emplace_back(std::move(e), m.success);
    else counters_.stale++;
  };
  const auto insert_cycle = [&] {
    for (auto& [actor, eps] : cycles.pending[cycles.version]) {  // actor-id order, then as published
      for (auto& [e, success] : eps) {
        store.insert(e);
        fresh.push_back(std::move(e));
        fresh_successes += success ? 1 : 0;
        counters_.inserted++;
      }
    }
    cycles.pending.erase(cycles.pending.begin(), cycles.pending.upper_bound(cycles.version));
    cycles.batches_left = sched.updates_per_version;
  };

  const auto accept = [&](const dds::Episode& m) {
    counters_.received++;
    try {
      replay::Episode e = to_replay_episode(m, options_.run, task);
      if (sched.lockstep) {
        hold(m, std::move(e));
        return;
      }
      store.insert(e);
      limiter.inserted(shape.steps);
      fresh.push_back(std::move(e));
      fresh_successes += m.success ? 1 : 0;
      counters_.inserted++;
    } catch (const std::exception& ex) {
      drop(m, ex.what());
    }
  };

  while (!stopping(options_)) {
    bool busy = false;
    // 1. Episodes: validate, store, count.
    for (int i = 0; i < 256 && episodes.take(message, 0ms); ++i) {
      busy = true;
      accept(message);
    }
    // 2. Credits and eval results.
    while (requests.take(request, 0ms)) {
      if (request.run != options_.run) continue;
      credits += request.credits;
      counters_.credits += request.credits;
      request_seq = request.request_seq;
      busy = true;
    }
    while (evals.take(eval, 0ms)) {
      if (eval.run == options_.run) rounds.add(eval);
    }
    for (const auto& round : rounds.take_complete()) {
      ++rounds_observed;
      const double metric = c.tda.metric == "test_return" ? round.mean_return() : round.success_rate();
      if (schedule) schedule->observe(metric);
      state.metrics.push_back(metric);
      if (rounds_observed % c.train.checkpoint_every == 0) checkpoint();
    }
    const bool learner_matched = batches.matched() > 0;
    // Lockstep: cycle v starts when all its episodes are in and, at an epoch's first cycle, the
    // last epoch's eval round has set eps (the in-process trainer observes before the next epoch).
    if (sched.lockstep && cycles.batches_left == 0 && learner_matched && cycles.complete(sched)) {
      const bool epoch_start = cycles.version > 0 && cycles.version % static_cast<std::uint32_t>(sched.versions_per_eval) == 0;
      const int round = static_cast<int>(cycles.version / static_cast<std::uint32_t>(sched.versions_per_eval));
      if (!schedule || !epoch_start || rounds_observed >= round) insert_cycle();
    }
    const float eps = schedule ? static_cast<float>(schedule->epsilon()) : 0.0f;
    // 3. The normaliser batch for the fresh episodes (HER-relabelled, T per episode).
    if (!fresh.empty() && learner_matched) {
      const int n = static_cast<int>(fresh.size()) * shape.steps;
      size_batch(batch, n, task, goal_dim, ag2);
      source.normalizer_batch(fresh, rng, {batch.o, batch.g, batch.u, batch.o2, ag2, batch.r});
      batch.run = options_.run;
      batch.request_seq = 0;
      batch.epsilon = eps;
      batch.augmented = fresh_successes;  // normaliser batches: successful episodes among them
      batch.resampled = batch.rejected = 0;
      if (batches.write(batch)) {
        fresh.clear();
        fresh_successes = 0;
        norm_steps_sent += n;
        counters_.norm_batches++;
      }
      busy = true;
    }
    // 4. Training batches: one per credit, while the rate limiter (lockstep: the cycle) allows.
    const auto may_sample = [&] {
      return sched.lockstep ? cycles.batches_left > 0 : store.size_episodes() > 0 && limiter.can_sample(B);
    };
    while (credits > 0 && learner_matched && fresh.empty() && may_sample()) {
      size_batch(batch, B, task, goal_dim, ag2);
      batch.augmented = batch.resampled = batch.rejected = 0;
      if (augment::Augmenter* augmenter = source.augmenter()) augmenter->reset_counts();
      source.next(store, eps, rng, augment_rng, {batch.o, batch.g, batch.u, batch.o2, ag2, batch.r});
      if (const augment::Augmenter* augmenter = source.augmenter()) {
        const auto& n = augmenter->counts();
        batch.augmented = static_cast<std::uint32_t>(n.augmented);
        batch.resampled = static_cast<std::uint32_t>(n.resampled);
        batch.rejected = static_cast<std::uint32_t>(n.rejected);
      }
      batch.run = options_.run;
      batch.request_seq = request_seq;
      batch.epsilon = eps;
      if (!batches.write(batch)) break;  // the learner stopped reading; credits stay
      limiter.sampled(B);
      --credits;
      counters_.batches++;
      busy = true;
      if (sched.lockstep) {
        if (--cycles.batches_left == 0) ++cycles.version;
        continue;
      }
      // New episodes go to the normaliser before the batches sampled after them.
      if (episodes.matched() > 0) break;
    }
    // 5. Async: actors pause while inserts run ahead of samples.
    const bool now_throttled = !sched.lockstep && !limiter.can_insert(shape.steps);
    if (now_throttled != throttled || Clock::now() - last_status > 1s) {
      throttled = now_throttled;
      publish_status();
    }
    if (!busy) {
      // Wait for the next episode (or a credit) without spinning.
      if (episodes.take(message, 2ms)) accept(message);
    }
  }
  checkpoint();
  if (options_.verbose) {
    std::fprintf(stderr, "replay: stopping; %lld episodes inserted, %lld dropped, %lld batches served, ratio %.3g\n",
                 static_cast<long long>(counters_.inserted.load()), static_cast<long long>(counters_.dropped.load()),
                 static_cast<long long>(counters_.batches.load()), limiter.ratio());
  }
}

}  // namespace tdaher::nodes
