#include "tdaher/train/lockstep_trainer.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <stdexcept>
#include <string>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"

namespace tdaher::train {
namespace {

// Calls fn(i) once for each i in [0, n), on up to `threads` threads (this one among them). The
// first exception thrown is rethrown here once every call has ended. The threads are OpenMP's
// pool, the one the learner's updates run on: between updates its threads spin a while before
// they sleep (libgomp's default wait), and a rollout on a thread of its own had to share a core
// with that spin (2.9 against 2.1-2.2 s of rollouts per 10,000 FetchPush fast env steps).
void parallel_for(int n, int threads, const std::function<void(int)>& fn) {
  threads = std::clamp(threads, 1, std::max(n, 1));
  std::exception_ptr error;
  std::mutex error_mu;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) if (threads > 1)
  for (int i = 0; i < n; ++i) {
    try {
      fn(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mu);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace

LockstepTrainer::LockstepTrainer(const config::RunConfig& config, std::string run_dir, bool resume)
    : config_(config),
      run_dir_(std::move(run_dir)),
      schedule_(experiment::in_process_schedule(config)),
      replay_(experiment::replay_parts(config), schedule_),
      learner_(experiment::learner_parts(config), schedule_),
      actors_(make_actors(config, schedule_)),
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
      throw std::runtime_error("cannot resume " + run_dir_ + " with " + key + " = " + asked[i].second +
                               ": the run has " + recorded[i].second + " (" + recorded_path +
                               "); a resumed run may change only its budget "
                               "(train.epochs, train.max_env_steps) and its threads");
    }
  }
  load_state();
  experiment::keep_progress_rows(run_dir_, rows_written_);
  experiment::write_file_atomically(recorded_path, [&](std::ostream& out) { out << config::to_yaml(config_); });
}

// Worker i is actor i of the lockstep schedule: its seed stream, its loop.
std::vector<std::unique_ptr<experiment::ActorLoop>> LockstepTrainer::make_actors(const config::RunConfig& c,
                                                                                 const experiment::NodeSchedule& s) {
  std::vector<std::unique_ptr<experiment::ActorLoop>> actors;
  for (int i = 0; i < c.train.n_actors; ++i) {
    const auto stream = experiment::kWorkerStreams + static_cast<std::uint64_t>(i);
    actors.push_back(std::make_unique<experiment::ActorLoop>(c, s, i, experiment::stream_seed(c.seed, stream)));
  }
  return actors;
}

void LockstepTrainer::for_each_actor(const std::function<void(std::size_t, experiment::ActorLoop&)>& fn) {
  const experiment::PolicyWeights policy{learner_.version(), learner_.ddpg().policy_parameters()};
  parallel_for(static_cast<int>(actors_.size()), rollout_threads_, [&](int i) {
    experiment::ActorLoop& a = *actors_[static_cast<std::size_t>(i)];
    a.set_policy(policy);
    fn(static_cast<std::size_t>(i), a);
  });
}

// One cycle, as the replay and learner nodes run it in lockstep: every worker's episodes into the
// replay (in worker order), the normaliser batch of them (baselines store_episode: T HER-relabelled
// transitions per episode), then the cycle's training batches, each one update.
namespace {

// Adds the wall seconds of fn() to `total`.
template <class F> decltype(auto) timed(double& total, F&& fn) {
  struct Stopwatch {
    double& total;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    ~Stopwatch() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } watch{total};
  return fn();
}

}  // namespace

void LockstepTrainer::run_cycle() {
  const int row = rows_written_;  // the row the cycle's statistics go to
  std::vector<std::vector<actor::EpisodeResult>> results(actors_.size());
  timed(phases_.rollouts, [&] {
    for_each_actor(
        [&](std::size_t i, experiment::ActorLoop& a) { results[i] = a.collect(config_.train.rollouts_per_actor); });
  });
  experiment::ReplayBatch& fresh = batch_;
  timed(phases_.replay, [&] {
    for (std::size_t i = 0; i < results.size(); ++i) {
      for (const actor::EpisodeResult& result : results[i]) {
        replay_.add(result.episode, {static_cast<std::uint32_t>(i), replay_.cycle_version(), result.success});
      }
    }
    if (!replay_.start_cycle()) throw std::logic_error("LockstepTrainer: the replay did not start the cycle");
    replay_.normalizer_batch(fresh);
  });
  timed(phases_.normalize, [&] { learner_.normalize(fresh.transitions, fresh.episodes, fresh.successes, row); });
  replay_.normalizer_batch_sent();

  // Each batch after the cycle's first is made while the update before it runs, on its idle
  // thread. The store and the sampler's streams are the same then as they would be after that
  // update, which reads neither, so the batches are the ones made one after the other.
  replay_.grant(config_.train.batches_per_cycle * experiment::updates_per_batch(config_));
  experiment::ReplayBatch* current = &batch_;
  experiment::ReplayBatch* next = &next_batch_;
  const std::function<void()> make_next = [&] { timed(phases_.sampling_beside, [&] { replay_.next_batch(*next); }); };
  const std::function<void()> last_of_cycle;  // nothing to make beside the cycle's last update
  bool have = replay_.may_sample();
  if (have) timed(phases_.sampling, [&] { replay_.next_batch(*current); });
  while (have) {
    replay_.batch_sent();
    have = replay_.may_sample();
    const experiment::ReplayBatch& b = *current;
    timed(phases_.updates, [&] {
      learner_.learn(b.transitions, {b.epsilon, b.offered, b.augmented, b.resampled, b.rejected}, row,
                     have ? make_next : last_of_cycle);
    });
    if (learner_.diverged()) {
      throw std::runtime_error(std::to_string(learner_.bad_in_a_row()) +
                               " updates in a row had non-finite losses or gradients: the learner diverged; "
                               "stopping (the last checkpoint written is the last good one)");
    }
    std::swap(current, next);
  }
}

void LockstepTrainer::run(const std::function<void(const experiment::EpochRow&)>& on_epoch,
                          const std::function<void(const CycleDone&)>& on_cycle) {
  // A resumed run's wall clock goes on from its checkpoint's.
  const auto start = std::chrono::steady_clock::now() - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(resumed_wall_s_));
  const auto& t = config_.train;
  const std::int64_t budget = experiment::budget_env_steps(config_);
  if (t.max_env_steps > 0 && learner_.env_steps() >= t.max_env_steps) return;  // a resumed run whose budget is spent
  // The eps the row's batches are sampled with: it moves only with a test round, at the row's end.
  const auto row_epsilon = [&] { return config_.tda.enabled ? replay_.epsilon() : 0.0; };
  for (int epoch = first_epoch_; epoch < t.epochs; ++epoch) {
    double epsilon = row_epsilon();
    bool budget_spent = false;
    for (int c = 0; c < t.cycles_per_epoch && !budget_spent; ++c) {
      run_cycle();
      const std::int64_t env_steps = learner_.env_steps();
      budget_spent = t.max_env_steps > 0 && env_steps >= t.max_env_steps;
      const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (on_cycle)
        on_cycle({epoch, c + 1, t.cycles_per_epoch, env_steps, learner_.ddpg().num_updates(), budget, wall_s});
      const bool epoch_end = c + 1 == t.cycles_per_epoch || budget_spent;
      // The run clock the nodes keep too: a round at each epoch's end and at each eval_every mark.
      const bool round_due = schedule_.round_due(static_cast<std::uint32_t>(env_steps / schedule_.cycle_env_steps));
      if (!epoch_end && !round_due) continue;
      const experiment::EpochRow row = finish_row(epoch, epsilon, start);
      if (!run_dir_.empty() && epoch_end &&
          ((epoch + 1) % t.checkpoint_every == 0 || epoch + 1 == t.epochs || budget_spent)) {
        timed(phases_.checkpoints, [&] {
          experiment::write_learner_checkpoint(run_dir_, learner_.ddpg());
          save_state(epoch + 1, row.wall_s);
        });
      }
      if (on_epoch) on_epoch(row);
      epsilon = row_epsilon();
    }
    if (budget_spent) break;
  }
}

// An unstable simulation must say so: MuJoCo's warnings of every worker's env (training and test
// episodes) since the previous row, on stderr.
void LockstepTrainer::report_sim_warnings(const experiment::EpochRow& row) {
  std::int64_t total = 0;
  const std::string* last = nullptr;
  for (const auto& a : actors_) {
    const actor::RolloutWorker* w = &a->worker();
    total += w->env().sim_warnings();
    if (w->env().sim_warnings() > 0) last = &w->env().last_sim_warning();
  }
  if (total > sim_warnings_reported_) {
    std::fprintf(stderr,
                 "warning: epoch %d, %lld env steps: MuJoCo reported %lld simulation warnings since the last row "
                 "(%lld in all; last: %s)\n",
                 row.epoch, static_cast<long long>(row.env_steps),
                 static_cast<long long>(total - sim_warnings_reported_), static_cast<long long>(total),
                 last ? last->c_str() : "");
  }
  sim_warnings_reported_ = total;
}

experiment::EpochRow LockstepTrainer::finish_row(int epoch, double epsilon,
                                                 std::chrono::steady_clock::time_point start) {
  experiment::EpochRow counts;
  counts.epoch = epoch;
  counts.env_steps = learner_.env_steps();
  counts.episodes = learner_.episodes();
  counts.updates = learner_.ddpg().num_updates();
  const TestResult test = timed(phases_.test, [&] { return evaluate(config_.train.n_test_rollouts); });
  counts.test_success_rate = test.success_rate;
  counts.test_mean_return = test.mean_return;
  replay_.observe(test.success_rate, test.mean_return);  // moves eps for the next row
  experiment::EpochRow row = learner_.make_row(rows_written_, counts, epsilon);
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report_sim_warnings(row);
  rows_.push_back(row);
  ++rows_written_;
  if (!run_dir_.empty()) experiment::append_progress_row(run_dir_, row);
  return row;
}

TestResult LockstepTrainer::evaluate(int episodes_per_worker) {
  std::vector<experiment::EvalReport> reports(actors_.size());
  for_each_actor([&](std::size_t i, experiment::ActorLoop& a) { reports[i] = a.evaluate(episodes_per_worker); });
  TestResult result;
  double episodes = 0;
  for (const experiment::EvalReport& r : reports) {  // sums in worker order, episode by episode
    result.success_rate += r.successes;
    for (const double ret : r.returns) result.mean_return += ret;
    episodes += r.episodes;
  }
  result.success_rate /= episodes;
  result.mean_return /= episodes;
  return result;
}

}  // namespace tdaher::train
