#include "tdaher/nodes/replay_node.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <thread>

#include "tdaher/replay/her_sampler.h"
#include "tdaher/replay/rate_limiter.h"
#include "tdaher/train/lockstep_trainer.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

replay::RewardFn reward_fn(const envs::TaskSpec& task, const config::RunConfig& c) {
  const auto type = c.reward == "dense" ? envs::RewardType::kDense : envs::RewardType::kSparse;
  return [&task, type](std::span<const float> ag, std::span<const float> g, std::span<float> r) {
    envs::compute_reward(ag, g, r, type, static_cast<float>(task.distance_threshold));
  };
}

void size_batch(dds::Batch& b, int n, const envs::TaskSpec& task, std::vector<float>& ag2) {
  const auto N = static_cast<std::size_t>(n);
  b.size = static_cast<std::uint32_t>(n);
  b.obs_dim = static_cast<std::uint32_t>(task.obs_dim());
  b.goal_dim = envs::kGoalDim;
  b.action_dim = envs::kActionDim;
  b.o.resize(N * task.obs_dim());
  b.o2.resize(N * task.obs_dim());
  b.g.resize(N * envs::kGoalDim);
  b.u.resize(N * envs::kActionDim);
  b.r.resize(N);
  ag2.resize(N * envs::kGoalDim);
}

}  // namespace

ReplayNode::ReplayNode(NodeOptions options) : options_(std::move(options)) {}

void ReplayNode::run() {
  const config::RunConfig& c = options_.config;
  const envs::TaskSpec& task = task_of(c);
  const AsyncSchedule sched = async_schedule(c);
  const replay::EpisodeShape shape{task.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps};
  replay::EpisodeStore store(shape, c.replay.capacity);
  replay::HerSampler sampler(c.her.strategy == "none" ? 0 : c.her.replay_k, reward_fn(task, c));
  replay::RateLimiter limiter(sched.samples_per_insert, sched.min_replay_size, sched.error_buffer);
  std::mt19937_64 rng(c.seed * 0x9e3779b97f4a7c15ULL + 1000001);
  std::mt19937_64 augment_rng(c.seed * 0x9e3779b97f4a7c15ULL + 3000001);
  auto augmenter = train::make_augmenter(c);
  auto schedule = c.tda.enabled ? train::make_schedule(c.tda) : nullptr;
  EvalRounds rounds(sched.versions_per_eval, options_.expected_actors);

  dds::Participant participant(participant_options(c, options_.run));
  auto episodes = participant.reader<dds::Episode>();
  auto requests = participant.reader<dds::BatchRequest>();
  auto evals = participant.reader<dds::EvalResult>();
  auto batches = participant.writer<dds::Batch>();
  auto status_writer = participant.writer<dds::NodeStatus>();
  if (options_.verbose) {
    std::fprintf(stderr, "replay: run %s, %s domain %d, spi %.3g, min size %lld, error buffer %.3g\n",
                 options_.run.c_str(), c.dds.vendor.c_str(), c.dds.domain_id, sched.samples_per_insert,
                 static_cast<long long>(sched.min_replay_size), sched.error_buffer);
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
    dds::NodeStatus s;
    s.run = options_.run;
    s.role = "replay";
    s.host = host_name();
    s.pid = static_cast<std::uint32_t>(::getpid());
    s.state = throttled ? "throttled" : "serving";
    const std::int64_t ins = counters_.inserted.load();
    s.episodes_per_s = dt > 0 && dt < 100 ? static_cast<double>(ins - inserted_at_status) / dt : 0.0;
    s.env_steps_per_s = s.episodes_per_s * envs::kMaxEpisodeSteps;
    s.buffer_size = static_cast<std::uint64_t>(store.size_transitions());
    s.epsilon = schedule ? static_cast<float>(schedule->epsilon()) : 0.0f;
    s.dropped = static_cast<std::uint64_t>(counters_.dropped.load());
    s.timestamp_ns = now_ns();
    (void)status_writer.write(s);  // best effort
    inserted_at_status = ins;
    last_status = now;
  };

  const auto accept = [&](const dds::Episode& m) {
    counters_.received++;
    try {
      replay::Episode e = to_replay_episode(m, options_.run, task);
      store.insert(e);
      limiter.inserted(shape.steps);
      fresh.push_back(std::move(e));
      fresh_successes += m.success ? 1 : 0;
      counters_.inserted++;
    } catch (const std::exception& ex) {
      const auto n = ++counters_.dropped;
      if (options_.verbose && (n <= 10 || n % 1000 == 0)) {
        std::fprintf(stderr, "replay: dropped episode %llu of actor %u (%lld dropped so far): %s\n",
                     static_cast<unsigned long long>(m.episode_seq), m.actor_id, static_cast<long long>(n), ex.what());
      }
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
      if (schedule) {
        schedule->observe(c.tda.metric == "test_return" ? round.mean_return() : round.success_rate());
      }
    }
    const float eps = schedule ? static_cast<float>(schedule->epsilon()) : 0.0f;
    const bool learner_matched = batches.matched() > 0;
    // 3. The normaliser batch for the fresh episodes (HER-relabelled, T per episode).
    if (!fresh.empty() && learner_matched) {
      replay::EpisodeStore recent(shape, static_cast<std::int64_t>(fresh.size()) * shape.steps);
      for (const auto& e : fresh) recent.insert(e);
      const int n = static_cast<int>(fresh.size()) * shape.steps;
      size_batch(batch, n, task, ag2);
      sampler.sample(recent, n, rng, {batch.o, batch.g, batch.u, batch.o2, ag2, batch.r});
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
    // 4. Training batches: one per credit, while the rate limiter allows.
    while (credits > 0 && learner_matched && store.size_episodes() > 0 && limiter.can_sample(B) && fresh.empty()) {
      size_batch(batch, B, task, ag2);
      const replay::BatchOut out{batch.o, batch.g, batch.u, batch.o2, ag2, batch.r};
      sampler.sample(store, B, rng, out);
      batch.augmented = batch.resampled = batch.rejected = 0;
      if (augmenter) {
        augmenter->reset_counts();
        augmenter->apply(eps, out, augment_rng);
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
      // New episodes go to the normaliser before the batches sampled after them.
      if (episodes.matched() > 0) break;
    }
    // 5. Actors pause while inserts run ahead of samples.
    const bool now_throttled = !limiter.can_insert(shape.steps);
    if (now_throttled != throttled || Clock::now() - last_status > 1s) {
      throttled = now_throttled;
      publish_status();
    }
    if (!busy) {
      // Wait for the next episode (or a credit) without spinning.
      if (episodes.take(message, 2ms)) accept(message);
    }
  }
  if (options_.verbose) {
    std::fprintf(stderr, "replay: stopping; %lld episodes inserted, %lld dropped, %lld batches served, ratio %.3g\n",
                 static_cast<long long>(counters_.inserted.load()), static_cast<long long>(counters_.dropped.load()),
                 static_cast<long long>(counters_.batches.load()), limiter.ratio());
  }
}

}  // namespace tdaher::nodes
