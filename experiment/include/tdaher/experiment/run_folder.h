// A run folder on disk, as both the in-process trainer and the learner node write it and `tdaher
// eval` and `tdaher render` read it: DIR/config.yaml (the resolved config), DIR/progress.csv (a
// header, then one EpochRow per test round) and DIR/checkpoints/learner.bin, written atomically;
// the default run name; and a run's policy loaded back into a rollout worker for test episodes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "tdaher/actor/rollout_worker.h"
#include "tdaher/config/config.h"
#include "tdaher/learner/ddpg.h"

namespace tdaher::experiment {

// One row of progress.csv: one test round (the in-process trainer: at each epoch's end and every
// train.eval_every env steps; the learner node: once per epoch). "This row's" below: since the
// previous row.
struct EpochRow {
  int epoch = 0;               // the epoch the round was taken in (rows of one epoch share it)
  std::int64_t env_steps = 0;  // training env steps so far (test rollouts not counted)
  std::int64_t episodes = 0;
  std::int64_t updates = 0;
  double wall_s = 0;
  double test_success_rate = 0;
  double test_mean_return = 0;
  double train_success_rate = 0;                       // of this row's exploring episodes
  double critic_loss = 0, actor_loss = 0, q_mean = 0;  // means over this row's updates
  double epsilon = 0;                                  // participation factor used in this row (0 without TDA)
  double aug_fraction = 0;                             // augmented / sampled transitions in this row
  std::int64_t aug_resampled = 0;                      // transforms re-drawn (action out of bounds) in this row
  std::int64_t aug_rejected = 0;  // transitions left unaugmented after every re-draw failed, this row
};

// The columns of progress.csv, in order, and one row formatted for it.
std::string progress_header();
std::string progress_line(const EpochRow& row);

// The epoch table on stdout, as `train` prints it in both schedules: its header, and one row
// (flushed, so that a supervisor's or a pipe's reader sees it at once).
void print_progress_header();
void print_progress_row(const EpochRow& row);

// The run name when none is given: TASK-seedN.
std::string default_run_name(const config::RunConfig& config);
// The run dir of a run named `run` when none is given: runs/RUN, below the working directory.
std::string default_run_dir(const std::string& run);

// Whether `dir` holds a run: its config.yaml, progress.csv or checkpoints/ folder exists.
bool holds_run(const std::string& dir);
// Where a new run asked to go into `dir` goes, so that no run is ever overwritten: `dir` itself
// when it holds no run, else the first of DIR-2, DIR-3, ... that holds none ("runs/x/" counts as
// "runs/x"). A run dir the user names is numbered the same way as a default one.
std::string fresh_run_dir(const std::string& dir);
// The same for an output file: `path` when nothing is there, else the first free STEM-2.EXT,
// STEM-3.EXT, ... beside it ("render-checkpoint.mp4" -> "render-checkpoint-2.mp4").
std::string fresh_file_path(const std::string& path);

// Creates run_dir/checkpoints and writes run_dir/config.yaml (resolved) and progress.csv's header.
void start_run_dir(const std::string& run_dir, const config::RunConfig& config);
// Appends progress_line(row) to run_dir/progress.csv.
void append_progress_row(const std::string& run_dir, const EpochRow& row);
// A resumed run: progress.csv keeps its header and first `rows` rows (those after the checkpoint
// are redone). Throws std::runtime_error when it has fewer.
void keep_progress_rows(const std::string& run_dir, int rows);

// Writes `path` through `write` into path.tmp, then renames it over `path`: a crash never leaves
// half a file. On a failure (a full disk, an unwritable folder) path.tmp is removed, `path` keeps
// its last contents, and std::runtime_error names the file and the system's reason (errno).
// `keep_previous`: the file it replaces stays as previous_path(path) (a hard link, so that `path`
// itself exists at every moment), the fallback of a resume that finds `path` broken.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                           bool keep_previous = false);
// "PATH.prev": the checkpoint before the newest.
std::string previous_path(const std::string& path);
// What load_newest loaded: `path` or previous_path(path), and, after a fallback, why the newest was
// refused ("PATH: why; resumed from the previous checkpoint PATH.prev"; "" when it loaded).
struct LoadedCheckpoint {
  std::string path;
  std::string warning;
};
// The one fallback rule of every checkpoint: `load(path)`, and when that throws, once
// `load(previous_path(path))` if that file exists. Throws std::runtime_error with the newest's
// error, joined with the previous one's ("...; and the previous one, PATH.prev: why") when both
// fail. `load` must leave its target usable or throw (the fallback loads over a failed attempt).
LoadedCheckpoint load_newest(const std::string& path, const std::function<void(const std::string& file)>& load);
// run_dir/checkpoints/learner.bin.
std::string learner_checkpoint_path(const std::string& run_dir);
// Writes run_dir/checkpoints/learner.bin atomically (a crash never leaves half a file), the one
// it replaces kept as learner.bin.prev.
void write_learner_checkpoint(const std::string& run_dir, const learner::Ddpg& ddpg);
// Loads a learner checkpoint file into `ddpg`; throws std::runtime_error naming the file and what
// is wrong with it (unreadable, empty, cut short, changed bytes, another architecture). `ddpg` is
// unchanged then.
void load_learner_checkpoint(const std::string& path, learner::Ddpg& ddpg);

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
// `episodes` deterministic episodes (seeded apart from training), calling on_episode(done, the
// episode) after each. Throws on a missing run.
using EpisodeCallback = std::function<void(int done, const actor::EpisodeResult& episode)>;
double evaluate_run(const std::string& run_dir, int episodes, const EpisodeCallback& on_episode = {});

}  // namespace tdaher::experiment
