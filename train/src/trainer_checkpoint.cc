// LockstepTrainer's whole state in RUN_DIR/checkpoints/trainer.bin (and the one before it in
// trainer.bin.prev), so that `train --inproc --resume` goes on with the run it would have run. The
// file is framed and checksummed (experiment/checked_file.h); its payload: the counters (epochs
// done, progress rows, sim warnings reported: i64 each), the last row's wall_s (f64), then as
// length-prefixed strings each worker's random streams (count first), the learner service
// (LearnerService::save_state: the nets, the env-step count) and the replay service
// (ReplayService::save: the store, the observed round metrics, the sampler's and augmenter's streams).
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "tdaher/experiment/checked_file.h"
#include "tdaher/train/lockstep_trainer.h"

namespace tdaher::train {
namespace {

constexpr experiment::Magic kMagic{'T', 'D', 'A', 'H', 'T', 'R', 'N', 'R'};
constexpr std::int64_t kVersion = 2;  // 1: the replay's parts inline
constexpr const char* kWhat = "trainer checkpoint";

}  // namespace

std::string LockstepTrainer::checkpoint_path(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "checkpoints" / "trainer.bin").string();
}

namespace {
experiment::CheckpointSlot trainer_slot(const std::string& run_dir) {
  return experiment::CheckpointSlot(LockstepTrainer::checkpoint_path(run_dir), kMagic, kVersion, kWhat);
}
}  // namespace

std::string LockstepTrainer::previous_checkpoint_path(const std::string& run_dir) {
  return experiment::previous_path(checkpoint_path(run_dir));
}

void LockstepTrainer::save_state(int epochs_done, double wall_s) const {
  experiment::PayloadWriter p;
  for (const std::int64_t v :
       {static_cast<std::int64_t>(epochs_done), static_cast<std::int64_t>(rows_written_), sim_warnings_reported_}) {
    p.put(v);
  }
  p.put(wall_s);
  p.put<std::uint64_t>(actors_.size());
  for (const auto& a : actors_) p.put_string(a->worker().save_streams());
  p.put_string(learner_.save_state());
  p.put_string(replay_.save());
  // Two are kept: should this one be lost or broken, a resume falls back to the one before.
  trainer_slot(run_dir_).save(p.bytes());
}

// Called only by the constructor: a bad file throws and the trainer is never made. The newest
// checkpoint that reads whole: trainer.bin, else the one before it (its workers, learner and
// replay loaded over the refused one's parts).
void LockstepTrainer::load_state() {
  experiment::LoadedCheckpoint loaded;
  try {
    loaded = trainer_slot(run_dir_).load(
        [&](std::string_view bytes, const std::string& path) { load_payload(bytes, path); });
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + "; start the run anew without --resume");
  }
  if (!loaded.warning.empty()) std::fprintf(stderr, "warning: %s\n", loaded.warning.c_str());
}

void LockstepTrainer::load_payload(std::string_view bytes, const std::string& path) {
  experiment::PayloadReader r(bytes, path);
  const auto epochs_done = r.get<std::int64_t>(), rows = r.get<std::int64_t>(), warnings = r.get<std::int64_t>();
  const auto wall_s = r.get<double>();
  if (epochs_done < 0 || rows < 0 || warnings < 0 || !(wall_s >= 0)) {
    r.fail("the trainer checkpoint's counters are out of range");
  }
  if (r.get<std::uint64_t>() != actors_.size()) {
    r.fail("the trainer checkpoint has another number of workers than train.n_actors = " +
           std::to_string(actors_.size()));
  }
  try {
    for (const auto& a : actors_) a->worker().load_streams(r.get_string());
    learner_.load_state(r.get_string(), path);
    replay_.load(r.get_string(), path);
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).starts_with(path)) throw;
    r.fail(e.what());
  }
  if (!r.done()) r.fail("the trainer checkpoint has bytes after its end");
  first_epoch_ = static_cast<int>(epochs_done);
  rows_written_ = static_cast<int>(rows);
  sim_warnings_reported_ = warnings;
  resumed_wall_s_ = wall_s;
}

}  // namespace tdaher::train
