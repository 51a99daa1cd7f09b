// The distributed run end to end through the tdaher binary, on FetchReach:
//  - lockstep (dds.schedule: lockstep) reproduces `tdaher train --inproc` bit for bit: the same
//    progress.csv except wall_s, with TDA on (so eps, the augmenter's stream and an early end at
//    max_env_steps are covered), with Fast DDS (domain 102) and with Cyclone DDS (domain 103);
//  - vendor interop: Cyclone DDS actors feed a Fast DDS replay and learner and the run learns
//    (domain 105);
//  - a SIGKILLed learner, then a SIGKILLed replay, are restarted from their checkpoints and the
//    run goes on to learn and end cleanly (domain 106);
//  - run names: the README's two train commands (Fast DDS, then the other vendor) leave two runs,
//    the second numbered FetchReach-seed0-2, learning on Cyclone DDS (domain 107); a run dir named
//    like mktemp's (a '.') runs on each vendor (domains 108, 109), a second run with a live run's name is refused (domains 118, 119), and a
//    node that fails at every start ends the run and a broken DDS profile is refused before any
//    node starts (domain 113);
//  - RHER's relay in lockstep reproduces --inproc on FetchPush (domain 117), and so does REDQ's
//    ensemble with a delayed actor on FetchReach with Cyclone DDS (domain 182);
//  - a run stopped with Ctrl-C after 3 rows resumes with `train --resume` to its budget, on each
//    vendor (domains 171, 172).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher_process.h"

namespace {

using tdaher::nodes::test::children_running;
using tdaher::nodes::test::csv_fields;
using tdaher::nodes::test::last_row;
using tdaher::nodes::test::node_logs;
using tdaher::nodes::test::Process;
using tdaher::nodes::test::read_file;
using tdaher::nodes::test::recent_test_success;
using tdaher::nodes::test::rows_without_wall_time;
using tdaher::nodes::test::Scratch;

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& rows) {
  std::string s;
  for (const auto& r : rows) s += r + "\n";
  return s;
}

const std::vector<std::string> kLockstepSets = {"--set", "train.n_actors=2",         "--set", "train.epochs=5",
                                                "--set", "train.max_env_steps=5000", "--set", "tda.enabled=true",
                                                "--set", "tda.r_target=1.0",         "--set", "tda.n_steps=3"};

// extra_sets go to both runs (e.g. a learner setting whose distributed code path differs).
void expect_lockstep_reproduces_inproc(const std::string& vendor, int domain,
                                       const std::vector<std::string>& extra_sets = {},
                                       const std::string& config_file = "fetch_reach.yaml", std::size_t rows = 3) {
  Scratch scratch("lockstep_" + vendor + "_" + std::to_string(domain), domain);
  const std::string config = TDAHER_CONFIG_DIR "/" + config_file;
  std::vector<std::string> inproc = {"train",    "--config",  config,
                                     "--inproc", "--run-dir", (scratch.dir / "inproc").string()};
  inproc.insert(inproc.end(), kLockstepSets.begin(), kLockstepSets.end());
  inproc.insert(inproc.end(), extra_sets.begin(), extra_sets.end());
  std::vector<std::string> dist = {"train",
                                   "--config",
                                   config,
                                   "--run-dir",
                                   (scratch.dir / "dist").string(),
                                   "--set",
                                   "dds.schedule=lockstep",
                                   "--set",
                                   "dds.vendor=" + vendor,
                                   "--set",
                                   "dds.domain_id=" + std::to_string(domain)};
  dist.insert(dist.end(), kLockstepSets.begin(), kLockstepSets.end());
  dist.insert(dist.end(), extra_sets.begin(), extra_sets.end());

  Process a(inproc, scratch.dir / "inproc.out");
  ASSERT_TRUE(a.started());
  ASSERT_EQ(a.wait(300s), 0) << read_file(scratch.dir / "inproc.out");
  Process b(dist, scratch.dir / "dist.out");
  ASSERT_TRUE(b.started());
  ASSERT_EQ(b.wait(300s), 0) << read_file(scratch.dir / "dist.out");

  const auto want = rows_without_wall_time(scratch.dir / "inproc" / "progress.csv");
  const auto got = rows_without_wall_time(scratch.dir / "dist" / "progress.csv");
  ASSERT_EQ(want.size(), rows + 1) << join(want);  // header + by default epochs 0, 1 and 2 (ended at 5000 env steps)
  EXPECT_EQ(join(got), join(want)) << "distributed lockstep (" << vendor << ") differs from --inproc\n"
                                   << read_file(scratch.dir / "dist.out");
  std::printf("lockstep over %s = in-process, %zu rows:\n%s", vendor.c_str(), want.size() - 1, join(want).c_str());
}

// Fast DDS with target updates between a cycle's gradient steps (the learner node's own path for
// ddpg.target_update_every), Cyclone with the default once-per-cycle update.
TEST(LockstepOverDds, ReproducesTheInProcessTrainerWithFastDds) {
  expect_lockstep_reproduces_inproc("fastdds", 102, {"--set", "ddpg.target_update_every=4"});
}

TEST(LockstepOverDds, ReproducesTheInProcessTrainerWithCycloneDds) {
  expect_lockstep_reproduces_inproc("cyclonedds", 103);
}

// train.eval_every: the nodes keep the in-process trainer's run clock, a row after the cycle that
// reaches each multiple of 700 env steps (cycles of 200) and at each epoch's end (2000).
TEST(LockstepOverDds, ReproducesTheInProcessTrainersEvalEveryRowsWithFastDds) {
  expect_lockstep_reproduces_inproc("fastdds", 175, {"--set", "train.eval_every=700"}, "fetch_reach.yaml", 9);
}

// RHER's relay: the replay node serves task and reach batches in turn, the learner takes twice the
// updates per version, the actors explore with the reach goal; FetchPush in 3 epochs of 400 steps.
TEST(LockstepOverDds, ReproducesTheInProcessRelayTrainerWithFastDds) {
  expect_lockstep_reproduces_inproc(
      "fastdds", 117,
      {"--set", "her.relay=true", "--set", "train.epochs=3", "--set", "train.cycles_per_epoch=4", "--set",
       "train.batches_per_cycle=4", "--set", "train.batch_size=64", "--set", "ddpg.hidden=32"},
      "fetch_push_fast.yaml");
}

// REDQ's ensemble with a delayed actor: the learner node draws each update's target critics from
// the seed and the update's number, and steps the actor on every second update, as in-process.
TEST(LockstepOverDds, ReproducesTheInProcessEnsembleTrainerWithCycloneDds) {
  expect_lockstep_reproduces_inproc("cyclonedds", 182,
                                    {"--set", "ddpg.critics=3", "--set", "ddpg.target_critics=2", "--set",
                                     "ddpg.actor_every=2", "--set", "ddpg.layer_norm=true"});
}

// Replay and learner on Fast DDS, two actor workers on Cyclone DDS: every Episode, EvalResult and
// PolicyWeights message crosses vendors (over UDP on 127.0.0.1; the vendors share no memory).
TEST(VendorInterop, CycloneActorsTrainWithAFastDdsReplayAndLearner) {
  Scratch scratch("interop_train", 105);
  const std::string config = TDAHER_CONFIG_DIR "/fetch_reach.yaml";
  const std::string run = scratch.dir.filename().string();
  const std::vector<std::string> common = {"--config", config, "--run", run, "--set", "dds.domain_id=105"};
  const auto args = [&](std::vector<std::string> head, std::vector<std::string> tail) {
    head.insert(head.end(), common.begin(), common.end());
    head.insert(head.end(), tail.begin(), tail.end());
    return head;
  };
  Process replay(args({"replay"}, {"--actors", "2", "--set", "dds.vendor=fastdds"}), scratch.dir / "replay.log");
  Process learner(
      args({"learner"}, {"--actors", "2", "--run-dir", (scratch.dir / "run").string(), "--set", "dds.vendor=fastdds"}),
      scratch.dir / "learner.log");
  Process actors(args({"actor"}, {"--count", "2", "--set", "dds.vendor=cyclonedds"}), scratch.dir / "actor.log");
  ASSERT_TRUE(replay.started() && learner.started() && actors.started());
  const auto start = std::chrono::steady_clock::now();
  const int code = learner.wait(300s);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string log = read_file(scratch.dir / "learner.log");
  ASSERT_EQ(code, 0) << "learner did not finish within 300 s\n" << log << read_file(scratch.dir / "actor.log");

  const auto rows = rows_without_wall_time(scratch.dir / "run" / "progress.csv");
  ASSERT_GE(rows.size(), 2u) << log;
  const std::vector<std::string> last = csv_fields(rows.back());
  ASSERT_GE(last.size(), 5u);
  const double success = std::stod(last[4]);  // test_success_rate (wall_s removed)
  std::printf("Cyclone actors -> Fast DDS replay/learner: %zu epochs, env steps %s, test success %.3f, %.1f s\n",
              rows.size() - 1, last[1].c_str(), success, wall);
  EXPECT_GE(std::stoll(last[1]), 10000);
  EXPECT_GE(recent_test_success(scratch.dir / "run" / "progress.csv"), 0.8) << log;
}

// The learner and then the replay die (SIGKILL) mid-run: each is restarted with --resume from its
// last checkpoint (learner: networks, optimiser, normaliser, counters; replay: the buffer, the
// rate limiter, eps's history), progress.csv goes on without repeating an epoch, and the run
// reaches its budget, learns and exits 0.
// Re-enabled in session 9: it failed 5 of 17 runs in session 8 (the resumed learner got
// normaliser batches but almost no training batches); after the nodes became loops over the
// experiment services (and flow control moved to its own reliable topic) it passed 12 of 12 runs
// on 2 cores beside two training runs. Which change cured it was not isolated (issue 15).
TEST(Restarts, AKilledLearnerAndAKilledReplayResumeFromTheirCheckpoints) {
  Scratch scratch("restarts", 106);
  const fs::path run_dir = scratch.dir / "run";
  // The actors follow the restarted learner's weights once the killed one's writer is not alive:
  // 2 s after the kill (the weights topic's liveliness lease, dds.cc qos_for). Before that lease
  // they waited for its participant's (Fast DDS: 20 s), and 10 epochs took 20 s on a fast machine.
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2", "--run-dir",
                 run_dir.string(), "--set", "dds.domain_id=106", "--set", "train.epochs=30"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const auto rows = [&] {
    const std::string csv = read_file(run_dir / "progress.csv");
    return static_cast<int>(std::count(csv.begin(), csv.end(), '\n')) - 1;
  };
  const auto kill_when = [&](const std::string& word, int min_rows) {
    const auto end = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(240s);
    while (std::chrono::steady_clock::now() < end) {
      const auto pids = children_running(train.pid(), word);
      if (rows() >= min_rows && !pids.empty()) return ::kill(pids.front(), SIGKILL) == 0;
      std::this_thread::sleep_for(100ms);
    }
    return false;
  };
  ASSERT_TRUE(kill_when(" learner ", 2)) << read_file(scratch.dir / "train.out");
  const auto killed = std::chrono::steady_clock::now();
  const int rows_at_kill = rows();
  // The next row is the restored policy's round: the actors must have followed the new writer.
  while (rows() <= rows_at_kill && std::chrono::steady_clock::now() - killed < tdaher::dds::test::scaled(120s)) {
    std::this_thread::sleep_for(50ms);
  }
  const double to_next_row = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::printf("learner killed: the next row %.1f s later\n", to_next_row);
  // On a failure the nodes' logs say why (it failed once in 10 clean-clone CI runs, session 30, with
  // no logs kept: the actors' lines on the weights they refused or kept aside are the evidence).
  EXPECT_LT(to_next_row, 15.0) << "the actors did not follow the restarted learner soon after its writer's 2 s lease "
                                  "(before it, they waited 20 s)\n"
                               << read_file(scratch.dir / "train.out") << node_logs(run_dir);
  ASSERT_TRUE(kill_when(" replay ", rows_at_kill + 2)) << read_file(scratch.dir / "train.out");
  const int code = train.wait(300s);
  const std::string out = read_file(scratch.dir / "train.out");
  ASSERT_EQ(code, 0) << out << node_logs(run_dir);
  EXPECT_NE(out.find("supervisor: learner restarted (restarts: 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("supervisor: replay restarted (restarts: 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("learner: resumed from"), std::string::npos) << out;
  EXPECT_NE(read_file(run_dir / "logs" / "replay.log").find("replay: resumed from"), std::string::npos);
  EXPECT_NE(read_file(run_dir / "logs" / "actor-0.log").find("following its successor"), std::string::npos);

  // Epochs strictly increase (none repeated), env steps never go back, and the run learned.
  const auto csv = rows_without_wall_time(run_dir / "progress.csv");
  ASSERT_GE(csv.size(), 4u) << out;
  long long last_epoch = -1, last_steps = -1;
  double success = 0;
  for (std::size_t i = 1; i < csv.size(); ++i) {
    const std::vector<std::string> f = csv_fields(csv[i]);
    ASSERT_GE(f.size(), 5u);
    EXPECT_GT(std::stoll(f[0]), last_epoch) << join(csv);
    EXPECT_GE(std::stoll(f[1]), last_steps) << join(csv);
    last_epoch = std::stoll(f[0]);
    last_steps = std::stoll(f[1]);
    success = std::stod(f[4]);
  }
  std::printf("restarted learner and replay: %zu rows, last epoch %lld, env steps %lld, test success %.3f\n%s",
              csv.size() - 1, last_epoch, last_steps, success, join(csv).c_str());
  EXPECT_GE(last_steps, 10000);
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << out;
}

// Every file of a folder with its bytes.
std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_file(e.path());
  }
  return files;
}

// A run stopped with Ctrl-C after 3 rows and resumed with `train --resume`, as a user does it (8
// actors, the default config): the resumed run trains to its budget, its updates grow as they
// would have, every row's env steps exceed the one before it (no row twice) and the learner names
// the checkpoint it loaded. (Before, actors that ran before the replay spoke flooded the resumed
// run, whose restored rate limiter wanted samples first: the learner counted 10,000 env steps
// and ended at its budget without one update.)
void expect_a_resumed_run_to_train_to_its_budget(const std::string& vendor, int domain) {
  Scratch scratch("resume_" + vendor, domain);
  const fs::path run_dir = scratch.dir / "run";
  const std::vector<std::string> args = {"train",
                                         "--config",
                                         TDAHER_CONFIG_DIR "/fetch_reach.yaml",
                                         "--run-dir",
                                         run_dir.string(),
                                         "--set",
                                         "dds.vendor=" + vendor,
                                         "--set",
                                         "dds.domain_id=" + std::to_string(domain)};
  const auto rows = [&] { return rows_without_wall_time(run_dir / "progress.csv"); };
  {
    Process first(args, scratch.dir / "first.out");
    ASSERT_TRUE(first.started());
    for (int i = 0; i < 2400 && rows().size() < 4 && first.wait(0s) == -1; ++i) std::this_thread::sleep_for(100ms);
    ASSERT_GE(rows().size(), 4u) << read_file(scratch.dir / "first.out");
    ::kill(first.pid(), SIGINT);
    ASSERT_EQ(first.wait(60s), 0) << read_file(scratch.dir / "first.out");
  }
  const std::vector<std::string> stopped = rows();
  std::vector<std::string> resume_args = args;
  resume_args.push_back("--resume");
  Process resumed(resume_args, scratch.dir / "resumed.out");
  ASSERT_TRUE(resumed.started());
  const int code = resumed.wait(300s);
  const std::string out = read_file(scratch.dir / "resumed.out");
  ASSERT_EQ(code, 0) << out << node_logs(run_dir);
  EXPECT_NE(out.find("learner: resumed from " + (run_dir / "checkpoints" / "learner.bin").string() + ": "),
            std::string::npos)
      << out;
  const std::vector<std::string> all = rows();
  ASSERT_GT(all.size(), stopped.size() + 3) << out;
  for (std::size_t i = 0; i < stopped.size(); ++i) EXPECT_EQ(all[i], stopped[i]) << "row " << i << " changed";
  long long last_steps = -1, last_updates = -1;
  int last_epoch = -1;
  for (std::size_t i = 1; i < all.size(); ++i) {
    const auto f = csv_fields(all[i]);
    const int epoch = std::stoi(f.at(0));
    const long long steps = std::stoll(f.at(1)), updates = std::stoll(f.at(3));
    EXPECT_GT(epoch, last_epoch) << "row " << i << ": " << all[i];
    EXPECT_GT(steps, last_steps) << "row " << i << ": " << all[i];
    // In an unbroken run each row adds about 400 updates (FetchReach: an epoch of 10 versions of
    // 40); the last, at the budget, a part of that.
    const bool after_resume = i >= stopped.size(), last = i + 1 == all.size();
    if (after_resume && !last) {
      EXPECT_GE(updates - last_updates, 200) << "row " << i << ": " << all[i] << "\n" << out;
    } else if (after_resume) {
      EXPECT_GT(updates, last_updates) << "row " << i << ": " << all[i] << "\n" << out;
    }
    last_epoch = epoch;
    last_steps = steps;
    last_updates = updates;
  }
  EXPECT_GE(last_steps, 10000) << out;
  EXPECT_GE(last_updates, 3000) << out;
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << out;
  std::printf("%s: resumed after %zu rows; %zu rows, last at %lld env steps and %lld updates\n", vendor.c_str(),
              stopped.size() - 1, all.size() - 1, last_steps, last_updates);
}

TEST(Resume, ARunStoppedWithCtrlCResumesToItsBudgetWithFastDds) {
  expect_a_resumed_run_to_train_to_its_budget("fastdds", 171);
}
TEST(Resume, ARunStoppedWithCtrlCResumesToItsBudgetWithCycloneDds) {
  expect_a_resumed_run_to_train_to_its_budget("cyclonedds", 172);
}

// The README's two training commands one after the other, as a user types them: no --run, no
// --run-dir. The first (Fast DDS) trains runs/FetchReach-seed0; the second, the other vendor's,
// finds a run there, says so first and trains runs/FetchReach-seed0-2 as run FetchReach-seed0-2
// (whose '-' Cyclone DDS refuses in a topic name as it is), changing no file of the first; a third
// on Fast DDS goes to FetchReach-seed0-3.
TEST(RunNames, TheReadmesTwoTrainCommandsLeaveTwoRunsOnTheDefaultName) {
  Scratch scratch("default_name", 107);
  const fs::path first_dir = scratch.dir / "runs" / "FetchReach-seed0",
                 second_dir = scratch.dir / "runs" / "FetchReach-seed0-2";
  Process first({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--set", "dds.domain_id=107"},
                scratch.dir / "first.out", scratch.dir);
  ASSERT_TRUE(first.started());
  ASSERT_EQ(first.wait(300s), 0) << read_file(scratch.dir / "first.out");
  EXPECT_NE(read_file(scratch.dir / "first.out").find("run FetchReach-seed0 (id "), std::string::npos);
  const auto before = files_of(first_dir);
  ASSERT_TRUE(before.count("progress.csv") && before.count("checkpoints/learner.bin") &&
              before.count("logs/replay.log"));

  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--set", "dds.vendor=cyclonedds", "--set",
                 "dds.domain_id=107"},
                scratch.dir / "train.out", scratch.dir);
  ASSERT_TRUE(train.started());
  const int code = train.wait(300s);
  const std::string out = read_file(scratch.dir / "train.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(out.find("restarted"), std::string::npos) << out;
  EXPECT_EQ(
      out.rfind("runs/FetchReach-seed0 holds a run: this one goes to runs/FetchReach-seed0-2 (to continue that one "
                "instead: --resume --run-dir runs/FetchReach-seed0)\n",
                0),
      0u)
      << out;
  EXPECT_NE(out.find("run FetchReach-seed0-2 (id "), std::string::npos) << out;
  EXPECT_NE(out.find(") on cyclonedds domain 107"), std::string::npos) << out;
  EXPECT_NE(read_file(second_dir / "config.yaml").find("  run: FetchReach-seed0-2\n"), std::string::npos);
  EXPECT_TRUE(files_of(first_dir) == before) << "the second run changed the first";
  const auto [steps, success] = last_row(second_dir / "progress.csv");
  std::printf("default run name, second run on Cyclone DDS: env steps %lld, test success %.3f\n", steps, success);
  EXPECT_GE(steps, 10000);
  EXPECT_GE(recent_test_success(second_dir / "progress.csv"), 0.8) << out;

  // A third, short, on Fast DDS: numbered past both, which stay as they were.
  const auto second_files = files_of(second_dir);
  Process third({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--set", "dds.domain_id=107", "--set",
                 "train.max_env_steps=1000"},
                scratch.dir / "third.out", scratch.dir);
  ASSERT_TRUE(third.started());
  ASSERT_EQ(third.wait(300s), 0) << read_file(scratch.dir / "third.out");
  const std::string third_out = read_file(scratch.dir / "third.out");
  EXPECT_EQ(third_out.rfind("runs/FetchReach-seed0 holds a run: this one goes to runs/FetchReach-seed0-3 ", 0), 0u)
      << third_out;
  EXPECT_NE(third_out.find("run FetchReach-seed0-3 (id "), std::string::npos) << third_out;
  EXPECT_NE(third_out.find(") on fastdds domain 107"), std::string::npos) << third_out;
  EXPECT_GE(last_row(scratch.dir / "runs" / "FetchReach-seed0-3" / "progress.csv").first, 1000) << third_out;
  EXPECT_TRUE(files_of(first_dir) == before) << "the third run changed the first";
  EXPECT_TRUE(files_of(second_dir) == second_files) << "the third run changed the second";
}

// dds.eval background: the actors' test episodes on their own threads. Every epoch gets its row,
// the run learns, and the replay stores exactly the episodes the actors sent.
TEST(BackgroundEval, EveryEpochHasItsRowAndEveryEpisodeIsStoredOnce) {
  Scratch scratch("background_eval", 153);
  const fs::path run_dir = scratch.dir / "run";
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "4", "--run-dir",
                 run_dir.string(), "--set", "dds.domain_id=153", "--set", "dds.eval=background"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const int code = train.wait(300s);
  const std::string out = read_file(scratch.dir / "train.out");
  ASSERT_EQ(code, 0) << out;
  const auto rows = rows_without_wall_time(run_dir / "progress.csv");
  EXPECT_EQ(rows.size(), 11u) << join(rows);  // header + epochs 0..9
  const auto [steps, success] = last_row(run_dir / "progress.csv");
  EXPECT_GE(steps, 10000);
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << out;
  long long sent = 0;
  for (int i = 0; i < 4; ++i) {
    const std::string log = read_file(run_dir / "logs" / ("actor-" + std::to_string(i) + ".log"));
    const auto at = log.find("actor: stopping; ");
    ASSERT_NE(at, std::string::npos) << log;
    sent += std::stoll(log.substr(at + 17));
  }
  const std::string replay = read_file(run_dir / "logs" / "replay.log");
  const auto at = replay.find("replay: stopping; ");
  ASSERT_NE(at, std::string::npos) << replay;
  EXPECT_EQ(std::stoll(replay.substr(at + 18)), sent) << replay;
  std::printf("background eval: %zu rows, env steps %lld, test success %.3f, %lld episodes\n", rows.size() - 1, steps,
              success, sent);
}

// A run dir made by `mktemp -d` (tmp.XXXXXXXXXX) names the run with a '.', on either vendor.
void expect_dotted_run_dir_runs(const std::string& vendor, int domain) {
  Scratch scratch("dotted_" + vendor, domain);
  const fs::path run_dir = scratch.dir / "tmp.Xy3kQ9bZ1a";
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2", "--run-dir",
                 run_dir.string(), "--set", "dds.vendor=" + vendor, "--set", "dds.domain_id=" + std::to_string(domain),
                 "--set", "train.max_env_steps=2000"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const int code = train.wait(240s);
  const std::string out = read_file(scratch.dir / "train.out");
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(out.find("restarted"), std::string::npos) << out;
  EXPECT_NE(read_file(run_dir / "config.yaml").find("  run: tmp.Xy3kQ9bZ1a\n"), std::string::npos);
  EXPECT_GE(last_row(run_dir / "progress.csv").first, 2000) << out;
}

TEST(RunNames, ADottedRunDirRunsWithFastDds) { expect_dotted_run_dir_runs("fastdds", 108); }
TEST(RunNames, ADottedRunDirRunsWithCycloneDds) { expect_dotted_run_dir_runs("cyclonedds", 109); }

// A second `train` with a live run's name on its domain is refused before it starts anything (it
// would share every topic); the live run goes on undisturbed. The first run's budget (100 epochs)
// only bounds a test that fails to stop it: it must still be running when the second one asks,
// however fast the learner (4,000 env steps once ended before the second run listened).
void expect_a_second_run_of_one_name_is_refused(const std::string& vendor, int domain) {
  Scratch scratch("same_name_" + vendor, domain);
  const auto args = [&](const std::string& dir) {
    return std::vector<std::string>{"train",
                                    "--config",
                                    TDAHER_CONFIG_DIR "/fetch_reach.yaml",
                                    "--actors",
                                    "2",
                                    "--run",
                                    "twice",
                                    "--run-dir",
                                    (scratch.dir / dir).string(),
                                    "--set",
                                    "dds.vendor=" + vendor,
                                    "--set",
                                    "dds.domain_id=" + std::to_string(domain),
                                    "--set",
                                    "train.epochs=100",
                                    "--set",
                                    "train.max_env_steps=100000"};
  };
  const fs::path first_csv = scratch.dir / "first" / "progress.csv";
  const auto rows = [&] {
    const std::string csv = read_file(first_csv);
    return std::count(csv.begin(), csv.end(), '\n');
  };
  Process first(args("first"), scratch.dir / "first.out");
  ASSERT_TRUE(first.started());
  // Its nodes are up and reporting once the learner has written a row.
  for (int i = 0;
       i < 1200 * static_cast<int>(tdaher::dds::test::test_time_scale()) && rows() < 2 && first.wait(0s) == -1; ++i)
    std::this_thread::sleep_for(100ms);
  ASSERT_GE(rows(), 2) << read_file(scratch.dir / "first.out");
  Process second(args("second"), scratch.dir / "second.out");
  ASSERT_TRUE(second.started());
  const int refused = second.wait(60s);
  const std::string out = read_file(scratch.dir / "second.out");
  EXPECT_NE(refused, 0) << out;
  EXPECT_NE(refused, -1) << out;
  EXPECT_NE(out.find("run twice is already running on " + vendor + " domain " + std::to_string(domain)),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(scratch.dir / "second" / "logs")) << "the refused run started something";
  // undisturbed: still running, and it writes another row after the refusal
  ASSERT_EQ(first.wait(0s), -1) << "the first run ended before the second was refused\n"
                                << read_file(scratch.dir / "first.out");
  const auto rows_at_refusal = rows();
  for (int i = 0; i < 1200 * static_cast<int>(tdaher::dds::test::test_time_scale()) && rows() <= rows_at_refusal &&
                  first.wait(0s) == -1;
       ++i)
    std::this_thread::sleep_for(100ms);
  EXPECT_GT(rows(), rows_at_refusal) << read_file(scratch.dir / "first.out");
  ::kill(first.pid(), SIGTERM);  // a signalled run stops its nodes and exits 0
  EXPECT_EQ(first.wait(60s), 0) << read_file(scratch.dir / "first.out");
  std::printf("%s: the second run of one name was refused:\n%s", vendor.c_str(), out.c_str());
}

TEST(RunNames, ASecondRunOfOneNameIsRefusedWithFastDds) { expect_a_second_run_of_one_name_is_refused("fastdds", 118); }
TEST(RunNames, ASecondRunOfOneNameIsRefusedWithCycloneDds) {
  expect_a_second_run_of_one_name_is_refused("cyclonedds", 119);
}

// A name no DDS topic can carry is refused before any process starts.
TEST(RunNames, AnUnmappableNameIsRefusedBeforeAnythingStarts) {
  Scratch scratch("bad_name", 113);
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--run", "my run!", "--run-dir",
                 (scratch.dir / "run").string(), "--set", "dds.domain_id=113"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  EXPECT_EQ(train.wait(30s), 105);  // CLI11's validation error
  const std::string out = read_file(scratch.dir / "train.out");
  EXPECT_NE(out.find("run name 'my run!' may only hold letters, digits, '_', '-', '.'"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(scratch.dir / "run")) << out;
}

// A node that fails at every start (here the learner: its run dir's checkpoints/ is a file): the
// run ends after three tries, with the node's error shown, instead of restarting it forever.
TEST(StartupFailure, ANodeThatFailsAtEveryStartEndsTheRunWithItsError) {
  Scratch scratch("startup_failure", 113);
  const fs::path run = scratch.dir / "run";
  fs::create_directories(run);
  std::ofstream(run / "checkpoints") << "not a folder\n";
  const auto start = std::chrono::steady_clock::now();
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2", "--run-dir", run.string(),
                 "--set", "dds.domain_id=113"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const int code = train.wait(120s);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string out = read_file(scratch.dir / "train.out");
  EXPECT_EQ(code, 1) << out;
  EXPECT_LT(wall, 60.0) << out;
  EXPECT_NE(out.find("learner failed at start-up 3 times in a row"), std::string::npos) << out;
  EXPECT_NE(out.find("checkpoints"), std::string::npos) << "the node's own error is not shown\n" << out;
  std::printf("a node failing at start-up ended the run in %.1f s:\n%s", wall, out.c_str());
}

// A DDS profile that is not XML: `train` itself fails on it (its check for a live run of the same
// name joins the domain first), with the vendor's error, before any node starts.
TEST(StartupFailure, ABrokenDdsProfileIsRefusedBeforeAnyNodeStarts) {
  Scratch scratch("broken_profile", 113);
  const fs::path profile = scratch.dir / "broken.xml";
  std::ofstream(profile) << "this is not XML\n";
  Process train(
      {"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2", "--run-dir",
       (scratch.dir / "run").string(), "--set", "dds.domain_id=113", "--set", "dds.profile=" + profile.string()},
      scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const int code = train.wait(60s);
  const std::string out = read_file(scratch.dir / "train.out");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("broken.xml"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(scratch.dir / "run" / "logs")) << "a node was started\n" << out;
}

}  // namespace
