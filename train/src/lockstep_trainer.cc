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
      replay_(config, experiment::in_process_schedule(config)),
      workers_(experiment::make_workers(config, config.train.n_actors, experiment::kWorkerStreams)),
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

// One cycle, as the replay and learner nodes run it in lockstep: every worker's episodes into the
// replay (in worker order), the normaliser batch of them (baselines store_episode: T HER-relabelled
// transitions per episode), then the cycle's training batches, each one update.
void LockstepTrainer::run_cycle(RowStart& row) {
  const auto results = run_workers(/*explore=*/true, config_.train.rollouts_per_actor);
  for (std::size_t i = 0; i < results.size(); ++i) {
    for (const actor::EpisodeResult& result : results[i]) {
      row.train_successes += result.success;
      replay_.add(result.episode, {static_cast<std::uint32_t>(i), replay_.cycle_version(), result.success});
    }
  }
  if (!replay_.start_cycle()) throw std::logic_error("LockstepTrainer: the replay did not start the cycle");
  const experiment::ReplayBatch& fresh = replay_.normalizer_batch();
  ddpg_.update_normalizers(fresh.transitions.o.data(), fresh.transitions.g.data(), fresh.transitions.size);
  env_steps_ += fresh.episodes * envs::kMaxEpisodeSteps;
  episodes_ += fresh.episodes;
  replay_.normalizer_batch_sent();

  replay_.grant(config_.train.batches_per_cycle * experiment::updates_per_batch(config_));
  while (replay_.may_sample()) {
    const experiment::ReplayBatch& b = replay_.next_batch();
    row.offered += b.offered;
    row.augmented += b.augmented;
    row.resampled += b.resampled;
    row.rejected += b.rejected;
    learn(b.transitions, row);
    replay_.batch_sent();
  }
}

void LockstepTrainer::learn(const learner::TransitionBatch& batch, RowStart& row) {
  const learner::UpdateStats s = ddpg_.update(batch);  // updates the targets at their interval
  if (s.skipped) {  // a non-finite loss or gradient: the learner has diverged if it goes on
    if (++skipped_in_a_row_ >= experiment::kMaxBadUpdatesInARow) {
      throw std::runtime_error(std::to_string(skipped_in_a_row_) +
                               " updates in a row had non-finite losses or gradients: the learner diverged; "
                               "stopping (the last checkpoint written is the last good one)");
    }
    return;
  }
  skipped_in_a_row_ = 0;
  row.stats_sum[0] += s.critic_loss;
  row.stats_sum[1] += s.actor_loss;
  row.stats_sum[2] += s.q_mean;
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
      run_cycle(from);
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

LockstepTrainer::RowStart LockstepTrainer::start_row() const {
  RowStart from;
  from.updates = ddpg_.num_updates();
  from.episodes = episodes_;
  from.epsilon = config_.tda.enabled ? replay_.epsilon() : 0.0;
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
  if (config_.tda.enabled) {
    row.aug_fraction = from.offered ? static_cast<double>(from.augmented) / static_cast<double>(from.offered) : 0.0;
    row.aug_resampled = from.resampled;
    row.aug_rejected = from.rejected;
  }
  replay_.observe(test.success_rate, test.mean_return);  // moves eps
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
