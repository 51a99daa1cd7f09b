#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/checked_file.h"
#include "tdaher/experiment/run_folder.h"

namespace tdaher::experiment {
namespace {

std::filesystem::path temp_run(const std::string& name) {
  auto dir =
      std::filesystem::temp_directory_path() / ("tdaher_experiment_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

// A folder that holds a run is never a new run's: the next free DIR-N is (a folder without a
// run, or missing, is taken as it is); a taken output file gets STEM-N.EXT.
TEST(RunFolderTest, ANewRunGoesBesideAnyRunItWouldOverwrite) {
  const auto dir = temp_run("fresh");
  const std::string run = (dir / "FetchReach-seed0").string();
  EXPECT_EQ(fresh_run_dir(run), run);  // missing
  std::filesystem::create_directories(dir / "FetchReach-seed0" / "logs");
  EXPECT_EQ(fresh_run_dir(run), run);  // a folder with no run in it (a start refused before the learner wrote)
  for (const char* marker : {"config.yaml", "progress.csv", "checkpoints"}) {
    const auto at = dir / "FetchReach-seed0" / marker;
    if (std::string(marker) == "checkpoints") {
      std::filesystem::create_directories(at);
    } else {
      std::ofstream(at) << "x";
    }
    EXPECT_EQ(fresh_run_dir(run), run + "-2") << marker;
    EXPECT_EQ(fresh_run_dir(run + "/"), run + "-2") << marker;
    std::filesystem::remove_all(at);
  }
  start_run_dir(run, config::RunConfig{});
  start_run_dir(run + "-2", config::RunConfig{});
  std::filesystem::create_directories(run + "-3");  // empty: free
  EXPECT_EQ(fresh_run_dir(run), run + "-3");

  const std::string video = (dir / "render-checkpoint.mp4").string();
  EXPECT_EQ(fresh_file_path(video), video);
  std::ofstream(video) << "x";
  EXPECT_EQ(fresh_file_path(video), (dir / "render-checkpoint-2.mp4").string());
  std::ofstream(dir / "render-checkpoint-2.mp4") << "x";
  EXPECT_EQ(fresh_file_path(video), (dir / "render-checkpoint-3.mp4").string());
  std::filesystem::remove_all(dir);
}

// A damaged checkpoint (a flipped byte, cut short, empty) is refused with a message naming the
// file and what is wrong, never loaded.
TEST(RunFolderTest, EvalRefusesADamagedCheckpointNamingIt) {
  const auto dir = temp_run("damaged");
  const config::RunConfig c = config::from_overrides({"ddpg.hidden=16"});
  start_run_dir(dir.string(), c);
  write_learner_checkpoint(dir.string(), learner::Ddpg(ddpg_config(c)));
  const auto path = dir / "checkpoints" / "learner.bin";
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto error_with = [&](const std::string& content) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
    try {
      evaluate_run(dir.string(), 1);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 3] = static_cast<char>(flipped[bytes.size() / 3] ^ 0x01);
  const std::string name = "refusing the learner checkpoint " + path.string() + ": Ddpg::load: ";
  EXPECT_EQ(error_with(flipped), name + "checksum mismatch: the file was changed or damaged after it was written");
  EXPECT_EQ(error_with(bytes.substr(0, bytes.size() - 100)).rfind(name + "stream truncated", 0), 0u);
  EXPECT_EQ(error_with(""), name + "stream truncated while reading magic");
  EXPECT_EQ(error_with(bytes), "(loaded)");
  std::filesystem::remove_all(dir);
}

// A full disk (the temporary file is /dev/full, where every write fails with ENOSPC) or a missing
// folder: the error names the file and the reason, the old file stays whole, no temporary is left.
TEST(RunFolderTest, AFailedCheckpointWriteKeepsTheLastGoodFile) {
  const auto dir = temp_run("full_disk");
  std::filesystem::create_directories(dir);
  const auto path = (dir / "learner.bin").string();
  write_file_atomically(path, [](std::ostream& out) { out << "good"; });
  std::filesystem::create_symlink("/dev/full", path + ".tmp");
  try {
    write_file_atomically(path, [](std::ostream& out) { out << std::string(1 << 20, 'x'); });
    ADD_FAILURE() << "a write to a full disk succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + path + ": writing " + path + ".tmp failed: No space left on device");
  }
  std::ifstream in(path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()), "good");
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(path + ".tmp")));
  const std::string missing = (dir / "no_such_folder" / "x.bin").string();
  try {
    write_file_atomically(missing, [](std::ostream& out) { out << "x"; });
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + missing + ": cannot create " + missing + ".tmp: No such file or directory");
  }
  std::filesystem::remove_all(dir);
}

// Every checkpoint's one fallback rule (load_newest) and the framed slot on it: a save keeps the
// file it replaces; a refused newest falls back once to PATH.prev with a warning naming both; both
// refused, the error names both; no PATH.prev, the newest's error alone.
TEST(RunFolderTest, ACheckpointFallsBackOnceToTheOneBefore) {
  const auto dir = temp_run("slot");
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "state.bin").string(), prev = previous_path(path);
  const CheckpointSlot slot(path, Magic{'T', 'E', 'S', 'T', 'S', 'L', 'O', 'T'}, 1, "test checkpoint");
  std::string got, from;
  const auto use = [&](std::string_view payload, const std::string& file) {
    if (payload == "refuse me") throw std::runtime_error(file + ": refused");
    got = payload;
    from = file;
  };
  try {
    slot.load(use);
    ADD_FAILURE() << "loaded a missing checkpoint";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": no test checkpoint to resume from");
  }
  slot.save("first");
  slot.save("second");
  EXPECT_EQ(slot.load(use).warning, "");
  EXPECT_EQ(got, "second");
  EXPECT_EQ(from, path);
  slot.save("refuse me");  // the newest: framed well, refused by its user
  const LoadedCheckpoint loaded = slot.load(use);
  EXPECT_EQ(got, "second");
  EXPECT_EQ(loaded.path, prev);
  EXPECT_EQ(loaded.warning, path + ": refused; resumed from the previous checkpoint " + prev);
  std::ofstream(prev, std::ios::binary) << "not framed";
  try {
    slot.load(use);
    ADD_FAILURE() << "loaded from two refused checkpoints";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": refused; and the previous one, " + prev + ": ", 0), 0u) << what;
  }
  std::filesystem::remove(prev);
  try {
    load_newest(path, [](const std::string& file) { throw std::runtime_error(file + ": broken"); });
    ADD_FAILURE() << "a refused checkpoint without a previous one loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": broken");
  }
  std::filesystem::remove_all(dir);
}

TEST(RunFolderTest, ProgressHasTheDocumentedColumns) {
  EXPECT_EQ(progress_header(),
            "epoch,env_steps,episodes,updates,wall_s,test_success_rate,test_mean_return,train_success_rate,"
            "critic_loss,actor_loss,q_mean,epsilon,aug_fraction,aug_resampled,aug_rejected");
}

}  // namespace
}  // namespace tdaher::experiment
