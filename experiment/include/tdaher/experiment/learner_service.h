// The learner service: what the learner does, without DDS. It takes the replay's batches (the
// normaliser batch of fresh episodes, then training batches, one update each), says when a
// weights version is complete and when the env-step budget is spent, turns eval rounds into
// progress rows, and saves and loads its checkpoint. The in-process trainer calls it in one thread;
// the learner node feeds it from DDS and publishes what it says to.
//
// Versions: 0 at the start, v + 1 after every updates_per_version updates (a cycle); round k is
// tested with the version the run clock says (NodeSchedule::round_version: k x versions_per_eval
// without train.eval_every). The row statistics
// (losses, Q, eps, TDA counts, training success) are summed per key; the node keys them by the
// round the version is in (round_key()), the in-process trainer by its progress row.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tdaher/config/config.h"
#include "tdaher/experiment/replay_service.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/learner/ddpg.h"

namespace tdaher::experiment {

// What a learner service is made of: learner_parts(config) builds it from a run config.
struct LearnerParts {
  learner::DdpgConfig ddpg;  // ddpg_config(config)
  bool tda = false;          // tda.enabled: rows report the augmentation counts
};
LearnerParts learner_parts(const config::RunConfig& config);

class LearnerService {
 public:
  LearnerService(const LearnerParts& parts, const NodeSchedule& schedule);

  // The normaliser batch of fresh episodes: its transitions into the normalisers, its episodes
  // into the env-step count (each T steps) and into row `key`'s training success.
  void normalize(const learner::TransitionBatch& batch, std::int64_t episodes, std::int64_t successes, int key);

  // What the replay reports with a training batch.
  struct BatchInfo {
    double epsilon = 0;
    std::int64_t offered = 0, augmented = 0, resampled = 0, rejected = 0;  // TDA's counts
  };
  enum class Learned {
    kSkipped,      // a non-finite loss or gradient: nothing changed (see diverged())
    kUpdated,      // one update
    kVersionDone,  // and it completed a weights version: publish version()
  };
  // One update on `batch`, summed into row `key`. Lockstep: the version that reaches the budget
  // is moved on to the next round's (the final eval) and budget_reached() turns true. `beside`
  // runs on the update's first idle thread (Ddpg::update).
  Learned learn(const learner::TransitionBatch& batch, const BatchInfo& info, int key,
                const std::function<void()>& beside = {});
  // A batch that could not be used (malformed): it counts toward diverged() like a skipped update.
  void reject_batch() { ++bad_in_a_row_; }
  // kMaxBadUpdatesInARow batches in a row rejected or skipped: stop rather than wait.
  bool diverged() const { return bad_in_a_row_ >= kMaxBadUpdatesInARow; }
  int bad_in_a_row() const { return bad_in_a_row_; }

  // Async: once the env-step budget is spent, the target nets take the online ones and the
  // version moves to the next round's, the final eval; true when that happened now (publish).
  bool finish_if_budget_spent();
  bool budget_reached() const { return budget_reached_; }
  // The round whose row ends the run (valid once budget_reached()).
  int final_round() const { return schedule_.rounds_by(version_); }

  std::uint32_t version() const { return version_; }
  int round_key() const { return schedule_.rounds_by(version_); }  // the round version() is in
  // Call when version() is published: a round's first version records the counts its row reports.
  void published();
  std::int64_t env_steps() const { return env_steps_; }
  std::int64_t episodes() const { return episodes_; }
  const learner::Ddpg& ddpg() const { return ddpg_; }
  learner::Ddpg& ddpg() { return ddpg_; }

  // The progress row of row `key`'s statistics (taken and forgotten) with the counts and test
  // results given. Its eps: `epsilon` when given (the in-process trainer's, constant over a row),
  // else the mean over the row's batches (0 without updates).
  EpochRow make_row(int key, EpochRow counts, std::optional<double> epsilon = {});
  // The node's row of eval round `round` (>= 1): the env steps and updates when its version was
  // published, the statistics of the round before (key round - 1).
  EpochRow round_row(int round, double test_success_rate, double test_mean_return, double wall_s);

  // The in-process trainer's checkpoint part: the learner (Ddpg::save), the version, the env-step
  // and episode counts and the bad updates in a row. load_state throws std::runtime_error naming
  // `context`; the service is unchanged then.
  std::string save_state() const;
  void load_state(std::string_view bytes, const std::string& context);

  // Distributed checkpoints: RUN_DIR/checkpoints/learner.bin (Ddpg) and learner_node.txt (the
  // counters at it, `rows` of progress.csv, and the newest version published); each save keeps
  // the pair it replaces as learner.bin.prev and learner_node.txt.prev.
  void save(const std::string& run_dir, int rows);
  // The newest version is written at every publication, so a resumed learner's are newer.
  void save_last_version(const std::string& run_dir) const;
  static bool can_resume(const std::string& run_dir);
  // Loads both files and moves the version just above every one published; returns the progress
  // rows at the checkpoint. A refused pair falls back to the previous one (resume_warning() then
  // says why); throws std::runtime_error naming the file when neither loads.
  int resume(const std::string& run_dir);
  const std::string& resume_warning() const { return resume_warning_; }
  // The learner checkpoint resume() loaded: learner.bin, or learner.bin.prev after a fallback.
  const std::string& resumed_from() const { return resumed_from_; }
  // The first eval round whose first version is version() or later: the rounds before it were
  // published by the learner before a resume, and their rows are on disk or lost with it.
  int first_new_round() const { return version_ == 0 ? 0 : schedule_.rounds_by(version_ - 1) + 1; }

 private:
  struct RowStats {
    double critic = 0, actor = 0, q = 0, epsilon = 0;
    std::int64_t updates = 0, actor_updates = 0, offered = 0, augmented = 0, resampled = 0, rejected = 0;
    std::int64_t train_episodes = 0, train_successes = 0;
  };

  bool tda_;
  NodeSchedule schedule_;
  learner::Ddpg ddpg_;
  std::uint32_t version_ = 0;
  std::int64_t env_steps_ = 0, episodes_ = 0;
  bool budget_reached_ = false;
  int bad_in_a_row_ = 0;
  std::map<int, RowStats> stats_;
  std::int64_t saved_env_steps_ = 0, saved_episodes_ = 0;  // at the newest save() (or resumed one)
  std::string resume_warning_, resumed_from_;
  int saved_rows_ = 0;
  std::map<std::uint32_t, std::pair<std::int64_t, std::int64_t>> at_version_;  // round versions: env steps, updates
};

}  // namespace tdaher::experiment
