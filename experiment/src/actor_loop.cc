#include "tdaher/experiment/actor_loop.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

#include "tdaher/experiment/builders.h"

namespace tdaher::experiment {

void NewestPolicy::offer(PolicyWeights weights) {
  auto p = std::make_shared<const PolicyWeights>(std::move(weights));
  const std::lock_guard<std::mutex> lock(mu_);
  newest_ = std::move(p);
}

std::shared_ptr<const PolicyWeights> NewestPolicy::get() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return newest_;
}

double EvalReport::mean_return() const {
  double sum = 0;
  for (const double r : returns) sum += r;  // in episode order
  return episodes ? sum / episodes : 0.0;
}

ActorLoop::ActorLoop(const config::RunConfig& config, const NodeSchedule& schedule, int actor_id, std::uint64_t seed,
                     bool verbose)
    : schedule_(schedule),
      n_test_rollouts_(config.train.n_test_rollouts),
      actor_id_(actor_id),
      verbose_(verbose),
      worker_(make_worker(config, seed)) {}

void ActorLoop::set_policy(const PolicyWeights& weights) {
  worker_->set_policy(weights.params);
  has_policy_ = true;
  version_ = weights.version;
}

std::vector<actor::EpisodeResult> ActorLoop::collect(int n) {
  std::vector<actor::EpisodeResult> out;
  for (int i = 0; i < n; ++i) out.push_back(worker_->run_episode(/*explore=*/true));
  return out;
}

EvalReport ActorLoop::evaluate(int n, const std::function<bool()>& stop) {
  EvalReport r;
  r.actor_id = actor_id_;
  r.policy_version = version_;
  for (; r.episodes < n && !(stop && stop()); ++r.episodes) {
    const actor::EpisodeResult e = worker_->run_episode(/*explore=*/false);
    r.successes += e.success ? 1 : 0;
    r.returns.push_back(e.episode_return);
  }
  return r;
}

void ActorLoop::evaluate_round(const std::function<void(const EvalReport&)>& sink, const std::function<bool()>& stop) {
  const EvalReport report = evaluate(n_test_rollouts_, stop);
  if (report.episodes > 0) sink(report);
}

void ActorLoop::publish(actor::EpisodeResult episode, const ActorSinks& sinks) {
  sinks.episode(actor_id_, seq_++, version_, std::move(episode));
}

bool ActorLoop::step(const std::shared_ptr<const PolicyWeights>& newest, bool paused, const ActorSinks& sinks,
                     const std::function<bool()>& stop) {
  return schedule_.lockstep ? step_lockstep(newest, sinks, stop) : step_async(newest, paused, sinks, stop);
}

bool ActorLoop::step_async(const std::shared_ptr<const PolicyWeights>& newest, bool paused, const ActorSinks& sinks,
                           const std::function<bool()>& stop) {
  if (newest && (!has_policy_ || newest->version != version_)) {
    const bool first = !has_policy_;
    try {
      set_policy(*newest);
      const int round = schedule_.rounds_by(newest->version);
      // A (re)started actor evaluates only rounds that begin at the version it first sees.
      if (first) last_round_ = schedule_.round_due(newest->version) ? round - 1 : round;
      if (round > last_round_ && round >= 1 && evaluates_rounds()) {
        last_round_ = round;
        if (sinks.round) {
          sinks.round(newest);
        } else {
          evaluate_round(sinks.eval, stop);
        }
      }
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "actor %d: ignoring weights %u: %s\n", actor_id_, newest->version, e.what());
    }
  }
  if (paused) return false;
  publish(worker_->run_episode(/*explore=*/true), sinks);  // random actions before the first weights
  lag_ = newest && newest->version > version_ ? newest->version - version_ : 0;
  return true;
}

bool ActorLoop::step_lockstep(const std::shared_ptr<const PolicyWeights>& newest, const ActorSinks& sinks,
                              const std::function<bool()>& stop) {
  if (!newest || newest->version < next_) return false;
  if (newest->version != next_ && next_ == 0 && verbose_) {
    std::fprintf(stderr,
                 "actor %d: joined at weights version %u (a restart?): this run no longer reproduces "
                 "the in-process one\n",
                 actor_id_, newest->version);
  }
  next_ = newest->version + 1;
  try {
    set_policy(*newest);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "actor %d: ignoring weights %u: %s\n", actor_id_, newest->version, e.what());
    return true;
  }
  if (schedule_.round_due(version_)) evaluate_round(sinks.eval, stop);
  for (int r = 0; r < schedule_.rollouts_per_actor && !(stop && stop()); ++r) {
    publish(worker_->run_episode(/*explore=*/true), sinks);
  }
  lag_ = 0;
  return true;
}

BackgroundEvaluator::BackgroundEvaluator(const config::RunConfig& config, const NodeSchedule& schedule, int actor_id,
                                         std::uint64_t seed, std::function<void(const EvalReport&)> sink,
                                         std::function<bool()> stop)
    : loop_(config, schedule, actor_id, seed),
      sink_(std::move(sink)),
      stop_(std::move(stop)),
      thread_([this] { run(); }) {}

BackgroundEvaluator::~BackgroundEvaluator() {
  {
    const std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void BackgroundEvaluator::submit(std::shared_ptr<const PolicyWeights> weights) {
  {
    const std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(weights));
  }
  cv_.notify_all();
}

int BackgroundEvaluator::pending() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(queue_.size()) + (running_ ? 1 : 0);
}

void BackgroundEvaluator::run() {
  // Lowering a thread's priority needs no privilege (raising it back would); if it fails the
  // tests run at the process's priority, as inline ones do.
  (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19);
  const auto stopped = [this] {
    if (stop_ && stop_()) return true;
    const std::lock_guard<std::mutex> lock(mu_);
    return done_;
  };
  while (true) {
    std::shared_ptr<const PolicyWeights> weights;
    {
      std::unique_lock<std::mutex> lock(mu_);
      // A timeout, not only the notifications: stop_ is the node's flag, which nothing signals.
      cv_.wait_for(lock, std::chrono::milliseconds(50), [this] { return done_ || !queue_.empty(); });
      if (done_ || (stop_ && stop_())) return;
      if (queue_.empty()) continue;
      weights = std::move(queue_.front());
      queue_.pop_front();
      running_ = true;
    }
    try {
      loop_.set_policy(*weights);
      loop_.evaluate_round(sink_, stopped);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "actor %d: not evaluating weights %u: %s\n", loop_.actor_id(), weights->version, e.what());
    }
    const std::lock_guard<std::mutex> lock(mu_);
    running_ = false;
  }
}

}  // namespace tdaher::experiment
