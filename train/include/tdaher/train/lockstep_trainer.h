// The baselines HER training loop in one process (her/her.py train): per epoch, cycles of
// {every worker collects its rollouts -> store -> normaliser update -> gradient steps -> target
// update}, then deterministic test rollouts. Reproducible: the same config gives the same rows.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/augment/augmenter.h"
#include "tdaher/augment/participation.h"
#include "tdaher/config/config.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::train {

// One row of progress.csv: one test round, at each epoch's end and every train.eval_every env
// steps. "This row's" below: since the previous row.
struct EpochRow {
  int epoch = 0;               // the epoch the round was taken in (rows of one epoch share it)
  std::int64_t env_steps = 0;  // training env steps so far (test rollouts not counted)
  std::int64_t episodes = 0;
  std::int64_t updates = 0;
  double wall_s = 0;
  double test_success_rate = 0;
  double test_mean_return = 0;
  double train_success_rate = 0;  // of this row's exploring episodes
  double critic_loss = 0, actor_loss = 0, q_mean = 0;  // means over this row's updates
  double epsilon = 0;              // participation factor used in this row (0 without TDA)
  double aug_fraction = 0;         // augmented / sampled transitions in this row
  std::int64_t aug_resampled = 0;  // transforms re-drawn (action out of bounds) in this row
  std::int64_t aug_rejected = 0;   // transitions left unaugmented after every re-draw failed, this row
};

// Where a running epoch is, after each of its cycles (for a progress line).
struct CycleDone {
  int epoch = 0;
  int cycle = 0, cycles = 0;     // cycles of this epoch done, of train.cycles_per_epoch
  std::int64_t env_steps = 0, updates = 0;
  std::int64_t budget_env_steps = 0;  // where the run ends: epochs' env steps, capped by max_env_steps
  double wall_s = 0;
};

struct TestResult {
  double success_rate = 0;
  double mean_return = 0;
};

// The run's random streams: seed s of stream k is stream_seed(s, k) (splitmix64). Rollout worker
// i draws from stream kWorkerStreams + i. The distributed lockstep schedule uses the same streams
// in the same processes' roles, which is what makes it reproduce this trainer's progress.csv.
inline constexpr std::uint64_t kWorkerStreams = 0;
inline constexpr std::uint64_t kSamplerStream = 1000000;
inline constexpr std::uint64_t kEvalStream = 2000000;
inline constexpr std::uint64_t kAugmentStream = 3000000;
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream);

// The augmenter and schedule a config asks for (nullptr when tda.enabled is false).
std::unique_ptr<augment::Augmenter> make_augmenter(const config::RunConfig& config);
std::unique_ptr<augment::ParticipationSchedule> make_schedule(const config::TdaParams& tda);

// The columns of progress.csv, in order, and one row formatted for it.
std::string progress_header();
std::string progress_line(const EpochRow& row);

// Creates run_dir/checkpoints and writes run_dir/config.yaml (resolved) and progress.csv's header.
void start_run_dir(const std::string& run_dir, const config::RunConfig& config);
// Writes `path` through `write` into path.tmp, then renames it over `path`: a crash never leaves
// half a file. On a failure (a full disk, an unwritable folder) path.tmp is removed, `path` keeps
// its last contents, and std::runtime_error names the file and the system's reason (errno).
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);
// Writes run_dir/checkpoints/learner.bin atomically (a crash never leaves half a file).
void write_learner_checkpoint(const std::string& run_dir, const learner::Ddpg& ddpg);
// Loads a learner checkpoint file into `ddpg`; throws std::runtime_error naming the file and what
// is wrong with it (unreadable, empty, cut short, changed bytes, another architecture). `ddpg` is
// unchanged then.
void load_learner_checkpoint(const std::string& path, learner::Ddpg& ddpg);

// Where a run ends, in training env steps: train.epochs epochs of cycles_per_epoch x n_actors x
// rollouts_per_actor episodes, capped by train.max_env_steps (both schedules stop there).
std::int64_t budget_env_steps(const config::RunConfig& config);

// The HER sampler a config asks for (strategy, k, futureactual, GER jitter; the task's reward).
replay::HerSampler make_her_sampler(const config::RunConfig& config);

// The learner's sizes and hyperparameters for a run config.
learner::DdpgConfig ddpg_config(const config::RunConfig& config);

class LockstepTrainer {
 public:
  // `run_dir` empty: nothing is written. Otherwise config.yaml, progress.csv and
  // checkpoints/learner.bin are written there (the folder is created).
  LockstepTrainer(const config::RunConfig& config, std::string run_dir);

  // Trains for train.epochs (or until train.max_env_steps); calls on_epoch after each test round
  // (each progress row) and on_cycle after each cycle.
  void run(const std::function<void(const EpochRow&)>& on_epoch = {},
           const std::function<void(const CycleDone&)>& on_cycle = {});

  // Test success and return over n deterministic episodes per worker with the current policy.
  TestResult evaluate(int episodes_per_worker);

  const learner::Ddpg& ddpg() const { return ddpg_; }
  const std::vector<EpochRow>& rows() const { return rows_; }

 private:
  // What a progress row counts from: the counters when its first cycle began.
  struct RowStart {
    std::int64_t updates = 0, episodes = 0;
    double epsilon = 0;
    double train_successes = 0, stats_sum[3] = {0, 0, 0};  // summed over the row's cycles
  };
  RowStart start_row();  // also resets the augmenter's counts
  // Takes the test round, moves the participation schedule, appends the row to progress.csv.
  EpochRow finish_row(int epoch, const RowStart& from, std::chrono::steady_clock::time_point start);
  void run_cycle(double* train_successes, double* stats_sum);
  // Every worker runs `episodes_per_worker` episodes with the current policy, the workers on
  // rollout_threads_ threads at once; the results per worker, in worker order.
  std::vector<std::vector<actor::EpisodeResult>> run_workers(bool explore, int episodes_per_worker);
  void update_normalizer(const std::vector<replay::Episode>& episodes);

  config::RunConfig config_;
  std::string run_dir_;
  const envs::TaskSpec& task_;
  learner::Ddpg ddpg_;
  replay::EpisodeStore store_;
  replay::HerSampler sampler_;
  std::vector<std::unique_ptr<actor::RolloutWorker>> workers_;
  std::mt19937_64 sample_rng_;
  std::unique_ptr<augment::Augmenter> augmenter_;
  std::unique_ptr<augment::ParticipationSchedule> schedule_;
  std::mt19937_64 augment_rng_;  // its own stream, so TDA off leaves every other draw unchanged
  learner::TransitionBatch batch_;
  std::vector<float> ag2_;  // achieved goals of the sampled next states (reward input)
  std::vector<EpochRow> rows_;
  std::int64_t env_steps_ = 0, episodes_ = 0;
  int rollout_threads_ = 1;
};

// A run's resolved config and one rollout worker acting with its last checkpoint's policy, seeded
// for deterministic test episodes: stream kEvalStream of the run's seed, or of `seed` when given
// (so without a seed its episodes are those evaluate_run measures).
struct RunPolicy {
  config::RunConfig config;
  std::unique_ptr<actor::RolloutWorker> worker;
};
// Loads DIR/config.yaml and DIR/checkpoints/learner.bin. Throws std::runtime_error naming the
// missing config or checkpoint.
RunPolicy load_run_policy(const std::string& run_dir, std::optional<std::uint64_t> seed = {});

// Loads DIR/config.yaml and DIR/checkpoints/learner.bin and measures test success over
// `episodes` deterministic episodes (seeded apart from training), calling on_episode(done) after
// each. Throws on a missing run.
double evaluate_run(const std::string& run_dir, int episodes, const std::function<void(int)>& on_episode = {});

}  // namespace tdaher::train
