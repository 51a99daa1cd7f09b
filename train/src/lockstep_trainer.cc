#include "tdaher/train/lockstep_trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"

namespace tdaher::train {
namespace {

// Calls fn(i) once for each i in [0, n), on up to `threads` threads (this one among them). The
// first exception thrown is rethrown here once every call has ended.
void parallel_for(int n, int threads, const std::function<void(int)>& fn) {
  threads = std::clamp(threads, 1, std::max(n, 1));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mu;
  const auto work = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mu);
        if (!error) error = std::current_exception();
      }
    }
  };
  {
    std::vector<std::jthread> helpers;
    for (int t = 1; t < threads; ++t) helpers.emplace_back(work);
    work();
  }  // joined
  if (error) std::rethrow_exception(error);
}

}  // namespace

LockstepTrainer::LockstepTrainer(const config::RunConfig& config, std::string run_dir, bool resume)
    : config_(config),
      run_dir_(std::move(run_dir)),
      task_(experiment::require_task(config.task)),
      ddpg_(experiment::ddpg_config(config)),
      store_({task_.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps}, config.replay.capacity),
      source_(config),
      workers_(experiment::make_workers(config, config.train.n_actors, experiment::kWorkerStreams)),
      sample_rng_(experiment::stream_seed(config.seed, experiment::kSamplerStream)),
      schedule_(config.tda.enabled ? experiment::make_schedule(config.tda) : nullptr),
      augment_rng_(experiment::stream_seed(config.seed, experiment::kAugmentStream)),
      rollout_threads_(experiment::resolve_threads(config.train.rollout_threads)) {
  if (resume) {
    if (run_dir_.empty()) throw std::invalid_argument("LockstepTrainer: resuming needs a run dir");
    resume_run_dir();
  } else if (!run_dir_.empty()) {
    experiment::start_run_dir(run_dir_, config_);
  }
}

void LockstepTrainer::resume_run_dir() {
  const auto dir = std::filesystem::path(run_dir_);
  const std::string recorded_path = (dir / "config.yaml").string();
  if (!std::filesystem::exists(recorded_path)) {
    throw std::runtime_error("no run to resume in " + run_dir_ + " (" + recorded_path + " is missing)");
  }
  const auto recorded = config::field_values(config::load(recorded_path));
  const auto asked = config::field_values(config_);
  for (std::size_t i = 0; i < asked.size(); ++i) {
    const std::string& key = asked[i].first;
    const bool may_change = std::find_if(std::begin(kResumableKeys), std::end(kResumableKeys),
                                         [&](const char* k) { return key == k; }) != std::end(kResumableKeys);
    if (!may_change && asked[i].second != recorded[i].second) {
      throw std::runtime_error("cannot resume " + run_dir_ + " with " + key + " = " + asked[i].second + ": the run has " +
                               recorded[i].second + " (" + recorded_path + "); a resumed run may change only its budget "
                               "(train.epochs, train.max_env_steps) and its threads");
    }
  }
  load_state();
  // progress.csv: the header and the rows up to the checkpoint (rows of epochs after it are redone).
  const auto progress = dir / "progress.csv";
  std::ifstream in(progress);
  std::string text, line;
  for (int n = 0; n <= rows_written_ && std::getline(in, line); ++n) text += line + "\n";
  in.close();
  if (std::count(text.begin(), text.end(), '\n') != rows_written_ + 1) {
    throw std::runtime_error(progress.string() + " has fewer rows than its trainer checkpoint (" +
                             std::to_string(rows_written_) + "); start the run anew without --resume");
  }
  experiment::write_file_atomically(progress.string(), [&](std::ostream& out) { out << text; });
  experiment::write_file_atomically(recorded_path, [&](std::ostream& out) { out << config::to_yaml(config_); });
}

// baselines her/ddpg.py store_episode: the normaliser sees HER-relabelled transitions of the new
// episodes only (T per episode), clipped like the learner's inputs.
void LockstepTrainer::update_normalizer(const std::vector<replay::Episode>& episodes) {
  const auto N = episodes.size() * envs::kMaxEpisodeSteps;
  std::vector<float> o(N * task_.obs_dim()), g(N * static_cast<std::size_t>(source_.goal_input_dim())),
      u(N * envs::kActionDim), o2(N * task_.obs_dim()), ag2(N * envs::kGoalDim), r(N);
  source_.normalizer_batch(episodes, sample_rng_, {o, g, u, o2, ag2, r});
  ddpg_.update_normalizers(o.data(), g.data(), static_cast<int>(N));
}

std::vector<std::vector<actor::EpisodeResult>> LockstepTrainer::run_workers(bool explore, int episodes_per_worker) {
  const std::vector<float> policy = ddpg_.policy_parameters();
  std::vector<std::vector<actor::EpisodeResult>> results(workers_.size());
  parallel_for(static_cast<int>(workers_.size()), rollout_threads_, [&](int i) {
    actor::RolloutWorker& w = *workers_[static_cast<std::size_t>(i)];
    w.set_policy(policy);
    for (int r = 0; r < episodes_per_worker; ++r) results[static_cast<std::size_t>(i)].push_back(w.run_episode(explore));
  });
  return results;
}

void LockstepTrainer::run_cycle(double* train_successes, double* stats_sum) {
  std::vector<replay::Episode> collected;
  for (auto& worker : run_workers(/*explore=*/true, config_.train.rollouts_per_actor)) {  // in worker order
    for (actor::EpisodeResult& result : worker) {
      *train_successes += result.success;
      collected.push_back(std::move(result.episode));
    }
  }
  for (const replay::Episode& e : collected) store_.insert(e);
  update_normalizer(collected);
  env_steps_ += static_cast<std::int64_t>(collected.size()) * envs::kMaxEpisodeSteps;
  episodes_ += static_cast<std::int64_t>(collected.size());

  const int B = config_.train.batch_size;
  const auto NB = static_cast<std::size_t>(B);
  batch_.size = B;
  batch_.o.resize(NB * task_.obs_dim());
  batch_.o2.resize(NB * task_.obs_dim());
  batch_.g.resize(NB * static_cast<std::size_t>(source_.goal_input_dim()));
  batch_.u.resize(NB * envs::kActionDim);
  batch_.r.resize(NB);
  ag2_.resize(NB * envs::kGoalDim);
  const replay::BatchOut out{batch_.o, batch_.g, batch_.u, batch_.o2, ag2_, batch_.r};
  const double eps = schedule_ ? schedule_->epsilon() : 0.0;
  for (int b = 0; b < config_.train.batches_per_cycle * experiment::updates_per_batch(config_); ++b) {
    source_.next(store_, eps, sample_rng_, augment_rng_, out);
    learn(stats_sum);
  }
}

void LockstepTrainer::learn(double* stats_sum) {
  const learner::UpdateStats s = ddpg_.update(batch_);  // updates the targets at their interval
  if (s.skipped) {  // a non-finite loss or gradient: the learner has diverged if it goes on
    if (++skipped_in_a_row_ >= experiment::kMaxBadUpdatesInARow) {
      throw std::runtime_error(std::to_string(skipped_in_a_row_) +
                               " updates in a row had non-finite losses or gradients: the learner diverged; "
                               "stopping (the last checkpoint written is the last good one)");
    }
    return;
  }
  skipped_in_a_row_ = 0;
  stats_sum[0] += s.critic_loss;
  stats_sum[1] += s.actor_loss;
  stats_sum[2] += s.q_mean;
}

void LockstepTrainer::run(const std::function<void(const experiment::EpochRow&)>& on_epoch,
                          const std::function<void(const CycleDone&)>& on_cycle) {
  // A resumed run's wall clock goes on from its checkpoint's.
  const auto start = std::chrono::steady_clock::now() - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(resumed_wall_s_));
  const auto& t = config_.train;
  const std::int64_t budget = experiment::budget_env_steps(config_);
  if (t.max_env_steps > 0 && env_steps_ >= t.max_env_steps) return;  // a resumed run whose budget is spent
  for (int epoch = first_epoch_; epoch < t.epochs; ++epoch) {
    RowStart from = start_row();
    bool budget_spent = false;
    for (int c = 0; c < t.cycles_per_epoch && !budget_spent; ++c) {
      const std::int64_t steps_before = env_steps_;
      run_cycle(&from.train_successes, from.stats_sum);
      budget_spent = t.max_env_steps > 0 && env_steps_ >= t.max_env_steps;
      const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (on_cycle) on_cycle({epoch, c + 1, t.cycles_per_epoch, env_steps_, ddpg_.num_updates(), budget, wall_s});
      const bool epoch_end = c + 1 == t.cycles_per_epoch || budget_spent;
      const bool round_due = t.eval_every > 0 && env_steps_ / t.eval_every > steps_before / t.eval_every;
      if (!epoch_end && !round_due) continue;
      const experiment::EpochRow row = finish_row(epoch, from, start);
      if (!run_dir_.empty() && epoch_end && ((epoch + 1) % t.checkpoint_every == 0 || epoch + 1 == t.epochs || budget_spent)) {
        experiment::write_learner_checkpoint(run_dir_, ddpg_);
        save_state(epoch + 1, row.wall_s);
      }
      if (on_epoch) on_epoch(row);
      from = start_row();
    }
    if (budget_spent) break;
  }
}

// An unstable simulation must say so: MuJoCo's warnings of every worker's env (training and test
// episodes) since the previous row, on stderr.
void LockstepTrainer::report_sim_warnings(const experiment::EpochRow& row) {
  std::int64_t total = 0;
  const std::string* last = nullptr;
  for (const auto& w : workers_) {
    total += w->env().sim_warnings();
    if (w->env().sim_warnings() > 0) last = &w->env().last_sim_warning();
  }
  if (total > sim_warnings_reported_) {
    std::fprintf(stderr,
                 "warning: epoch %d, %lld env steps: MuJoCo reported %lld simulation warnings since the last row "
                 "(%lld in all; last: %s)\n",
                 row.epoch, static_cast<long long>(row.env_steps), static_cast<long long>(total - sim_warnings_reported_),
                 static_cast<long long>(total), last ? last->c_str() : "");
  }
  sim_warnings_reported_ = total;
}

LockstepTrainer::RowStart LockstepTrainer::start_row() {
  RowStart from;
  from.updates = ddpg_.num_updates();
  from.episodes = episodes_;
  if (augment::Augmenter* a = source_.augmenter()) {
    from.epsilon = schedule_->epsilon();
    a->reset_counts();
  }
  return from;
}

experiment::EpochRow LockstepTrainer::finish_row(int epoch, const RowStart& from, std::chrono::steady_clock::time_point start) {
  experiment::EpochRow row;
  row.epoch = epoch;
  row.epsilon = from.epsilon;
  row.env_steps = env_steps_;
  row.episodes = episodes_;
  row.updates = ddpg_.num_updates();
  row.train_success_rate = from.train_successes / static_cast<double>(episodes_ - from.episodes);
  const auto updates = static_cast<double>(ddpg_.num_updates() - from.updates);
  if (updates > 0) {
    row.critic_loss = from.stats_sum[0] / updates;
    row.actor_loss = from.stats_sum[1] / updates;
    row.q_mean = from.stats_sum[2] / updates;
  }
  const TestResult test = evaluate(config_.train.n_test_rollouts);
  row.test_success_rate = test.success_rate;
  row.test_mean_return = test.mean_return;
  if (augment::Augmenter* a = source_.augmenter()) {
    const augment::AugmentCounts& n = a->counts();
    row.aug_fraction = n.sampled ? static_cast<double>(n.augmented) / static_cast<double>(n.sampled) : 0.0;
    row.aug_resampled = n.resampled;
    row.aug_rejected = n.rejected;
    metrics_observed_.push_back(config_.tda.metric == "test_return" ? test.mean_return : test.success_rate);
    schedule_->observe(metrics_observed_.back());
  }
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report_sim_warnings(row);
  rows_.push_back(row);
  ++rows_written_;
  if (!run_dir_.empty()) experiment::append_progress_row(run_dir_, row);
  return row;
}

TestResult LockstepTrainer::evaluate(int episodes_per_worker) {
  TestResult result;
  for (const auto& worker : run_workers(/*explore=*/false, episodes_per_worker)) {  // sums in worker order
    for (const actor::EpisodeResult& e : worker) {
      result.success_rate += e.success;
      result.mean_return += e.episode_return;
    }
  }
  const auto n = static_cast<double>(workers_.size() * static_cast<std::size_t>(episodes_per_worker));
  result.success_rate /= n;
  result.mean_return /= n;
  return result;
}

}  // namespace tdaher::train
