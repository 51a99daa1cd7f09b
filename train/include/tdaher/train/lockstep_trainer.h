// The baselines HER training loop in one process (her/her.py train): per epoch, cycles of
// {every worker collects its rollouts -> store -> normaliser update -> gradient steps -> target
// update}, then deterministic test rollouts. Reproducible: the same config gives the same rows.
// Its parts come from experiment/builders.h; it writes the run folder of experiment/run_folder.h.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/config/config.h"
#include "tdaher/experiment/actor_loop.h"
#include "tdaher/experiment/learner_service.h"
#include "tdaher/experiment/replay_service.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/learner/ddpg.h"

namespace tdaher::train {

// Where a running epoch is, after each of its cycles (for a progress line).
struct CycleDone {
  int epoch = 0;
  int cycle = 0, cycles = 0;  // cycles of this epoch done, of train.cycles_per_epoch
  std::int64_t env_steps = 0, updates = 0;
  std::int64_t budget_env_steps = 0;  // where the run ends: epochs' env steps, capped by max_env_steps
  double wall_s = 0;
};

struct TestResult {
  double success_rate = 0;
  double mean_return = 0;
};

class LockstepTrainer {
 public:
  // `run_dir` empty: nothing is written. Otherwise config.yaml, progress.csv,
  // checkpoints/learner.bin (the policy) and checkpoints/trainer.bin (the whole state, for
  // `resume`) are written there (the folder is created), the checkpoints at each epoch's end
  // every train.checkpoint_every epochs.
  // resume: goes on from run_dir's trainer.bin exactly as the run would have gone on (the same
  // rows follow); progress.csv keeps the rows up to that checkpoint. The config may differ from
  // run_dir's config.yaml only in kResumableKeys (which it then rewrites). Throws
  // std::runtime_error naming the file or the key when it cannot resume.
  LockstepTrainer(const config::RunConfig& config, std::string run_dir, bool resume = false);

  // Config keys a resumed run may change: its budget, its threads and its profile.
  static constexpr const char* kResumableKeys[] = {"train.epochs", "train.max_env_steps", "train.rollout_threads",
                                                   "ddpg.threads", "train.profile"};

  // Wall seconds this object's run() spent in each part (measured always, two clock reads a part:
  // `tdaher train --inproc --set train.profile=true` prints them; docs/results/scaling.md).
  struct PhaseSeconds {
    double rollouts = 0;     // the workers' exploring episodes (train.rollout_threads at once)
    double replay = 0;       // episodes into the store, the cycle start, the normaliser batch made
    double normalize = 0;    // the normaliser batch into the learner's normalisers
    double sampling = 0;     // HER (+ TDA) training batches (ReplayService::next_batch): a cycle's first
    double updates = 0;      // gradient steps (LearnerService::learn)
    double test = 0;         // test rounds
    double checkpoints = 0;  // learner.bin and trainer.bin
    // The cycle's other batches, each made beside the update before it on that update's idle
    // thread (Ddpg::update's `beside`): inside `updates`, so not in sum().
    double sampling_beside = 0;
    double sum() const { return rollouts + replay + normalize + sampling + updates + test + checkpoints; }
  };
  const PhaseSeconds& phase_seconds() const { return phases_; }
  static std::string checkpoint_path(const std::string& run_dir);  // run_dir/checkpoints/trainer.bin
  // The checkpoint before it (trainer.bin.prev): a resume falls back to it, with a warning on
  // stderr, when trainer.bin is missing, cut short or changed.
  static std::string previous_checkpoint_path(const std::string& run_dir);

  // Trains for train.epochs (or until train.max_env_steps); calls on_epoch after each test round
  // (each progress row) and on_cycle after each cycle.
  void run(const std::function<void(const experiment::EpochRow&)>& on_epoch = {},
           const std::function<void(const CycleDone&)>& on_cycle = {});

  // Test success and return over n deterministic episodes per worker with the current policy.
  TestResult evaluate(int episodes_per_worker);

  const learner::Ddpg& ddpg() const { return learner_.ddpg(); }
  // The rows this object wrote (a resumed run's earlier rows are in progress.csv only).
  const std::vector<experiment::EpochRow>& rows() const { return rows_; }
  int first_epoch() const { return first_epoch_; }  // 0, or the epochs a resumed run had done
  std::int64_t env_steps() const { return learner_.env_steps(); }

 private:
  // checkpoints/trainer.bin (trainer_checkpoint.cc); load_state only from the constructor.
  void save_state(int epochs_done, double wall_s) const;
  void load_state();
  void load_payload(std::string_view bytes, const std::string& path);  // one checkpoint's payload
  void resume_run_dir();
  // Takes the test round, moves the participation schedule, appends the row to progress.csv.
  // `epsilon`: the participation factor the row's batches were sampled with.
  experiment::EpochRow finish_row(int epoch, double epsilon, std::chrono::steady_clock::time_point start);
  void run_cycle();
  void report_sim_warnings(const experiment::EpochRow& row);
  static std::vector<std::unique_ptr<experiment::ActorLoop>> make_actors(const config::RunConfig& config,
                                                                         const experiment::NodeSchedule& schedule);
  // fn(i, actor i) for every actor loop, with the learner's current policy, on rollout_threads_
  // threads at once (each loop has its own env and random streams).
  void for_each_actor(const std::function<void(std::size_t, experiment::ActorLoop&)>& fn);

  config::RunConfig config_;
  std::string run_dir_;
  const experiment::NodeSchedule schedule_;  // in_process_schedule: lockstep
  // The services the nodes run, called in one thread: the store, HER + TDA batches and eps; the
  // nets, their updates and the row statistics (keyed by progress row).
  experiment::ReplayService replay_;
  experiment::LearnerService learner_;
  std::vector<std::unique_ptr<experiment::ActorLoop>> actors_;  // worker i: the lockstep schedule's actor i
  // The cycle's batches: the one an update takes and the next, made beside it (their buffers are reused).
  experiment::ReplayBatch batch_, next_batch_;
  std::vector<experiment::EpochRow> rows_;
  int rollout_threads_ = 1;
  std::int64_t sim_warnings_reported_ = 0;  // MuJoCo warnings of the workers' envs already reported
  int rows_written_ = 0;                    // progress rows of the whole run, resumed ones included
  int first_epoch_ = 0;                     // where run() starts: the epochs a resumed checkpoint had done
  double resumed_wall_s_ = 0;               // the run's wall seconds at that checkpoint
  PhaseSeconds phases_;
};

}  // namespace tdaher::train
