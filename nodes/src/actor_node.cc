#include "tdaher/nodes/actor_node.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/learner/policy.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Latest {
  std::mutex mu;
  std::shared_ptr<const dds::PolicyWeights> weights;  // null before the first
  std::atomic<bool> throttled{false};
  std::atomic<std::uint32_t> version{0};
  std::atomic<std::uint32_t> lag{0};
};

}  // namespace

ActorNode::ActorNode(NodeOptions options, int first_id, int count)
    : options_(std::move(options)), first_id_(first_id), count_(count) {}

void ActorNode::run() {
  const config::RunConfig& c = options_.config;
  const envs::TaskSpec& task = experiment::require_task(c.task);
  const experiment::NodeSchedule sched = experiment::node_schedule(c);
  const learner::DdpgConfig dc = experiment::ddpg_config(c);
  if (sched.lockstep && (first_id_ < 0 || first_id_ + count_ > sched.actors)) {
    throw std::invalid_argument("dds.schedule lockstep: actor ids " + std::to_string(first_id_) + ".." +
                                std::to_string(first_id_ + count_ - 1) + " are outside 0.." +
                                std::to_string(sched.actors - 1) + " (train.n_actors = " + std::to_string(sched.actors) + ")");
  }

  dds::Participant participant(participant_options(c, options_.run));
  auto episodes = participant.writer<dds::Episode>();
  auto evals = participant.writer<dds::EvalResult>();
  auto status_writer = participant.writer<dds::NodeStatus>();
  auto weights = participant.reader<dds::PolicyWeights>();
  auto statuses = participant.reader<dds::NodeStatus>();
  Latest latest;
  // Episodes are volatile: publish only once the replay is matched.
  while (!stopping(options_) && !episodes.wait_for_matched(1, 200ms)) {
  }

  const auto per = static_cast<std::uint32_t>(sched.versions_per_eval);
  // n_test_rollouts deterministic episodes with the policy of `version`, one EvalResult.
  const auto evaluate = [&](actor::RolloutWorker& w, int id, std::uint32_t version) {
    dds::EvalResult r;
    r.run = options_.run;
    r.actor_id = static_cast<std::uint32_t>(id);
    r.policy_version = version;
    double successes = 0, returns = 0;
    int n = 0;
    for (; n < c.train.n_test_rollouts && !stopping(options_); ++n) {
      const actor::EpisodeResult e = w.run_episode(/*explore=*/false);
      successes += e.success;
      returns += e.episode_return;
    }
    if (n == 0) return;
    r.episodes = static_cast<std::uint32_t>(n);
    r.success_rate = static_cast<float>(successes / n);
    r.mean_return = static_cast<float>(returns / n);
    // Lockstep: the replay waits for every result (with the learner: 2 readers); async: best effort.
    (void)evals.wait_for_matched(sched.lockstep ? 2 : 1, sched.lockstep ? 10s : 2s);
    if (evals.write(r)) counters_.evals++;
    else counters_.dropped++;
  };
  const auto publish = [&](actor::EpisodeResult e, int id, std::uint64_t seq, std::uint32_t version) {
    dds::Episode m;
    m.run = options_.run;
    m.actor_id = static_cast<std::uint32_t>(id);
    m.episode_seq = seq;
    m.policy_version = version;
    m.obs_dim = static_cast<std::uint32_t>(task.obs_dim());
    m.goal_dim = envs::kGoalDim;
    m.action_dim = envs::kActionDim;
    m.steps = envs::kMaxEpisodeSteps;
    m.o = std::move(e.episode.o);
    m.ag = std::move(e.episode.ag);
    m.g = std::move(e.episode.g);
    m.u = std::move(e.episode.u);
    m.success = e.success;
    m.episode_return = static_cast<float>(e.episode_return);
    if (episodes.write(m)) {
      counters_.episodes++;
      counters_.env_steps += envs::kMaxEpisodeSteps;
    } else {
      counters_.dropped++;
    }
  };
  const auto newest = [&] {
    std::lock_guard<std::mutex> lock(latest.mu);
    return latest.weights;
  };

  // Async: explore with the newest weights, evaluate at each new round, pause while throttled.
  const auto async_worker = [&](int id) {
    // Seeded by run seed, actor id and pid, so a restarted actor does not replay its episodes.
    const auto w = experiment::make_worker(
        c, experiment::stream_seed(c.seed ^ (static_cast<std::uint64_t>(::getpid()) << 20), static_cast<std::uint64_t>(id)));
    std::uint32_t have = 0;
    bool has_any = false;
    int last_round = 0;
    std::uint64_t seq = 0;
    while (!stopping(options_)) {
      std::shared_ptr<const dds::PolicyWeights> p = newest();
      if (p && (!has_any || p->version != have)) {
        try {
          w->set_policy(p->params);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "actor %d: ignoring weights %u: %s\n", id, p->version, e.what());
          p = nullptr;
        }
        if (p) {
          const int round = static_cast<int>(p->version / per);
          // A (re)started actor evaluates only rounds that begin at the version it first sees.
          if (!has_any) last_round = p->version % per == 0 ? round - 1 : round;
          has_any = true;
          have = p->version;
          if (round > last_round && round >= 1) {
            last_round = round;
            evaluate(*w, id, have);
          }
        }
      }
      if (latest.throttled.load()) {
        std::this_thread::sleep_for(2ms);
        continue;
      }
      publish(w->run_episode(/*explore=*/true), id, seq++, have);
      const std::uint32_t newest_version = latest.version.load();
      latest.lag = newest_version > have ? newest_version - have : 0;
    }
  };

  // Lockstep: worker i is the in-process trainer's worker i (same seed stream). With every weights
  // version v: evaluate first when v starts an eval round, then rollouts_per_actor episodes.
  const auto lockstep_worker = [&](int id) {
    const auto w = experiment::make_worker(
        c, experiment::stream_seed(c.seed, experiment::kWorkerStreams + static_cast<std::uint64_t>(id)));
    std::uint32_t next = 0;  // the version this worker collects for next
    std::uint64_t seq = 0;
    while (!stopping(options_)) {
      const std::shared_ptr<const dds::PolicyWeights> p = newest();
      if (!p || p->version < next) {
        std::this_thread::sleep_for(1ms);
        continue;
      }
      if (p->version != next && next == 0 && options_.verbose) {
        std::fprintf(stderr, "actor %d: joined at weights version %u (a restart?): this run no longer reproduces "
                             "the in-process one\n", id, p->version);
      }
      try {
        w->set_policy(p->params);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "actor %d: ignoring weights %u: %s\n", id, p->version, e.what());
        next = p->version + 1;
        continue;
      }
      if (p->version > 0 && p->version % per == 0) evaluate(*w, id, p->version);
      for (int r = 0; r < sched.rollouts_per_actor && !stopping(options_); ++r) {
        publish(w->run_episode(/*explore=*/true), id, seq++, p->version);
      }
      next = p->version + 1;
      latest.lag = 0;
    }
  };

  std::vector<std::thread> threads;
  for (int i = 0; i < count_; ++i) {
    if (sched.lockstep) threads.emplace_back(lockstep_worker, first_id_ + i);
    else threads.emplace_back(async_worker, first_id_ + i);
  }
  if (options_.verbose) {
    std::fprintf(stderr, "actor: run %s, %d workers (ids %d..%d)\n", options_.run.c_str(), count_, first_id_,
                 first_id_ + count_ - 1);
  }

  auto last_status = Clock::now();
  std::int64_t episodes_at_status = 0;
  dds::PolicyWeights w;
  dds::NodeStatus s;
  while (!stopping(options_)) {
    if (weights.take(w, 50ms) && w.run == options_.run) {
      // Unusable weights (wrong size, NaN/Inf, a stddev <= 0) never reach the workers: they keep
      // the policy they have.
      if (const std::string problem = learner::policy_parameters_problem(dc, w.params); !problem.empty()) {
        const auto n = ++counters_.dropped;
        if (n <= 10 && options_.verbose) {
          std::fprintf(stderr, "actor: dropped weights version %u (%lld dropped so far): %s\n", w.version,
                       static_cast<long long>(n), problem.c_str());
        }
      } else {
        auto p = std::make_shared<const dds::PolicyWeights>(std::move(w));
        latest.version = p->version;
        std::lock_guard<std::mutex> lock(latest.mu);
        latest.weights = std::move(p);
      }
    }
    while (statuses.take(s, 0ms)) {
      if (s.run == options_.run && s.role == "replay") latest.throttled = s.state == "throttled";
    }
    if (Clock::now() - last_status > 1s) {
      const double dt = std::chrono::duration<double>(Clock::now() - last_status).count();
      dds::NodeStatus me = status_of_this_node(options_.run, "actor");
      me.actor_id = first_id_;
      me.actor_workers = static_cast<std::uint32_t>(count_);
      me.state = latest.throttled ? "paused" : "collecting";
      const std::int64_t n = counters_.episodes.load();
      me.episodes_per_s = static_cast<double>(n - episodes_at_status) / dt;
      me.env_steps_per_s = me.episodes_per_s * envs::kMaxEpisodeSteps;
      me.weight_version = latest.version;
      me.policy_lag = latest.lag;
      me.dropped = static_cast<std::uint64_t>(counters_.dropped.load());
      me.episodes = static_cast<std::uint64_t>(n);
      (void)status_writer.write(me);
      episodes_at_status = n;
      last_status = Clock::now();
    }
  }
  for (auto& t : threads) t.join();
  if (options_.verbose) {
    std::fprintf(stderr, "actor: stopping; %lld episodes, %lld evals, %lld dropped\n",
                 static_cast<long long>(counters_.episodes.load()), static_cast<long long>(counters_.evals.load()),
                 static_cast<long long>(counters_.dropped.load()));
  }
}

}  // namespace tdaher::nodes
