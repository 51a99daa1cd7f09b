#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include <unistd.h>

#include "tdaher/experiment/run_folder.h"
#include "tdaher/train/lockstep_trainer.h"

namespace tdaher::train {
namespace {

std::filesystem::path temp_run(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("tdaher_train_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

// A progress.csv file without its wall_s column (the only one that depends on the machine).
std::string without_wall_time(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    cols.erase(cols.begin() + 4);  // wall_s
    for (const auto& c : cols) out += c + ",";
    out += "\n";
  }
  return out;
}

std::string progress_without_wall_time(const std::filesystem::path& run) {
  return without_wall_time(run / "progress.csv");
}

// The rows recorded for the learner's matrix products (TDAHER_GEMM) and the instruction set this
// build targets (-march=native): Eigen's and libxsmm's kernels, and their AVX-512 and AVX2 paths,
// add in different orders, so their float results differ in the last bits, and the runs drift
// apart from the first epoch. Each set was recorded with the same code, by Release builds:
// data/eigen/avx512 up to 2026-12-20, data/eigen/avx2 on 2026-12-21 on an AVX2 EPYC,
// data/libxsmm/* on 2026-12-24 (avx2: built for x86-64-v3 with libxsmm held to its AVX2 kernels,
// LIBXSMM_TARGET=hsw, a build that gives data/eigen/avx2's rows with Eigen). The sanitizer build
// (preset debug) compiles our float code otherwise and drifts too (its FetchReach run also ends
// at 1.0, by other rows), so there the rows are not compared.
void expect_recorded_rows(const std::filesystem::path& run, const std::string& name) {
#if !TDAHER_RECORDED_ROWS_APPLY
  std::cout << "rows not compared with data/*/" << name << ": recorded by Release builds\n";
  (void)run;
#else
#if defined(__AVX512F__)
  const char* isa = "avx512";
#elif defined(__AVX2__)
  const char* isa = "avx2";
#else
  const char* isa = "none";  // no recorded rows: the comparison fails, naming the missing file
#endif
  const auto path = std::filesystem::path(TDAHER_TRAIN_TEST_DATA) / TDAHER_GEMM_NAME / isa / name;
  EXPECT_TRUE(std::filesystem::exists(path)) << "no rows recorded for this instruction set: " << path;
  EXPECT_EQ(progress_without_wall_time(run), without_wall_time(path));
#endif
}

// The README's claim: FetchReach reaches >= 0.9 test success within 10,000 env steps. And the run
// with one learner thread is the one recorded before the refactors of the data path
// (data/GEMM/ISA/fetch_reach_seed0_rows.csv; data/eigen/avx512 holds the rows of
// docs/results/data/reach/her_seed0.csv): every
// change since must leave them as they were.
TEST(LockstepTrainerTest, LearnsFetchReachWithinTenThousandStepsWithTheRecordedRows) {
  config::RunConfig c = config::load(std::string(TDAHER_CONFIG_DIR) + "/fetch_reach.yaml");
  c.ddpg.threads = 1;
  const auto dir = temp_run("reach_seed0");
  LockstepTrainer trainer(c, dir.string());
  double best = 0;
  trainer.run([&](const experiment::EpochRow& row) {
    EXPECT_LE(row.env_steps, 10000);
    best = std::max(best, row.test_success_rate);
  });
  EXPECT_GE(trainer.rows().back().test_success_rate, 0.9);
  EXPECT_EQ(trainer.rows().back().env_steps, 10000);
  EXPECT_EQ(trainer.rows().back().updates, 10 * 10 * 40);
  expect_recorded_rows(dir, "fetch_reach_seed0_rows.csv");
  std::filesystem::remove_all(dir);
}

// The first 40,000-step epoch of FetchPush, seed 0, default config (TDA on, batch 2048), with one
// learner thread: data/GEMM/ISA/fetch_push_seed0_epoch1_rows.csv was recorded before the experiment core's
// services took over the data path (issue 11), and every change since must leave it as it was.
// About 2 min on one core.
TEST(LockstepTrainerTest, TheFirstFetchPushEpochGivesTheRecordedRow) {
  config::RunConfig c = config::load(std::string(TDAHER_CONFIG_DIR) + "/fetch_push.yaml");
  c.train.epochs = 1;
  c.ddpg.threads = 1;
  const auto dir = temp_run("push_seed0_epoch1");
  LockstepTrainer trainer(c, dir.string());
  trainer.run();
  ASSERT_EQ(trainer.rows().size(), 1u);
  EXPECT_EQ(trainer.rows().back().env_steps, 40000);
  expect_recorded_rows(dir, "fetch_push_seed0_epoch1_rows.csv");
  std::filesystem::remove_all(dir);
}

// FetchPush in 2 epochs of 2 cycles, 2 workers, 5 small updates a cycle: the seed last.
std::vector<std::string> small_push_run(const std::string& seed) {
  return {"task=FetchPush",
          "train.epochs=2",
          "train.cycles_per_epoch=2",
          "train.n_actors=2",
          "train.batches_per_cycle=5",
          "train.n_test_rollouts=2",
          "ddpg.hidden=32",
          "seed=" + seed};
}

TEST(LockstepTrainerTest, TheSameSeedReproducesProgressCsv) {
  const auto overrides = small_push_run("7");
  const auto a = temp_run("repro_a"), b = temp_run("repro_b"), c = temp_run("repro_c");
  LockstepTrainer(config::from_overrides(overrides), a.string()).run();
  LockstepTrainer(config::from_overrides(overrides), b.string()).run();
  auto other_seed = overrides;
  other_seed.back() = "seed=8";
  LockstepTrainer(config::from_overrides(other_seed), c.string()).run();
  const std::string pa = progress_without_wall_time(a);
  EXPECT_EQ(std::count(pa.begin(), pa.end(), '\n'), 3);  // header + 2 epochs
  EXPECT_EQ(pa, progress_without_wall_time(b));
  EXPECT_NE(pa, progress_without_wall_time(c));
  for (const auto& d : {a, b, c}) std::filesystem::remove_all(d);
}

// The profile's parts (train.profile) are each measured, and together within the run's wall time.
TEST(LockstepTrainerTest, ThePhaseTimesCoverTheRunsParts) {
  const auto dir = temp_run("phases");
  LockstepTrainer trainer(config::from_overrides(small_push_run("0")), dir.string());
  const auto start = std::chrono::steady_clock::now();
  trainer.run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& p = trainer.phase_seconds();
  for (const double part :
       {p.rollouts, p.replay, p.normalize, p.sampling, p.updates, p.test, p.checkpoints, p.sampling_beside}) {
    EXPECT_GT(part, 0.0);
  }
  EXPECT_LE(p.sum(), wall);
  EXPECT_LT(p.sampling_beside, p.updates);  // the batches after a cycle's first are made inside the updates
  std::filesystem::remove_all(dir);
}

// The workers' episodes (training and test) run on rollout_threads threads; merged in worker
// order, they give the same progress.csv for 1, 2 and 5 threads (5 > the 4 workers), TDA on.
TEST(LockstepTrainerTest, ProgressIsTheSameForAnyNumberOfRolloutThreads) {
  const auto overrides = std::vector<std::string>{"task=FetchPush",
                                                  "train.epochs=2",
                                                  "train.cycles_per_epoch=2",
                                                  "train.n_actors=4",
                                                  "train.batches_per_cycle=3",
                                                  "train.n_test_rollouts=2",
                                                  "ddpg.hidden=32",
                                                  "tda.enabled=true",
                                                  "seed=3"};
  std::string reference;
  for (const int threads : {1, 2, 5}) {
    auto o = overrides;
    o.push_back("train.rollout_threads=" + std::to_string(threads));
    const auto dir = temp_run("threads" + std::to_string(threads));
    LockstepTrainer(config::from_overrides(o), dir.string()).run();
    const std::string p = progress_without_wall_time(dir);
    EXPECT_EQ(std::count(p.begin(), p.end(), '\n'), 3) << p;
    if (reference.empty()) {
      reference = p;
    } else {
      EXPECT_EQ(p, reference) << threads << " rollout threads changed the run";
    }
    std::filesystem::remove_all(dir);
  }
}

// ddpg.threads splits each update across learner threads: a fixed count gives the same
// progress.csv every time and for any number of rollout threads. Two threads split an update by
// pass and compute one thread's update itself; three slice the batch, another run (the same up to
// float rounding, which the rows' digits show).
TEST(LockstepTrainerTest, AFixedLearnerThreadCountReproducesTheRun) {
  const auto overrides = small_push_run("4");
  const auto progress = [&](const std::string& learner_threads, const std::string& rollout_threads) {
    auto o = overrides;
    o.push_back("ddpg.threads=" + learner_threads);
    o.push_back("train.rollout_threads=" + rollout_threads);
    const auto dir = temp_run("learner_threads" + learner_threads + "_" + rollout_threads);
    LockstepTrainer(config::from_overrides(o), dir.string()).run();
    const std::string p = progress_without_wall_time(dir);
    std::filesystem::remove_all(dir);
    return p;
  };
  const std::string two = progress("2", "1");
  EXPECT_EQ(std::count(two.begin(), two.end(), '\n'), 3) << two;
  EXPECT_EQ(progress("2", "1"), two);
  EXPECT_EQ(progress("2", "2"), two);
  EXPECT_EQ(progress("1", "1"), two);
  EXPECT_NE(progress("3", "1"), two);
}

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A run stopped after its second epoch and resumed from checkpoints/trainer.bin gives the rows
// and the policy of the same run not stopped: the store, the learner and its Adam, the random
// streams of the sampler, the augmenter and every worker, and TDA's schedule go on where they
// were (TDA on, the relay on, two test rounds per epoch). progress.csv keeps its rows up to the
// checkpoint and config.yaml takes the new budget.
TEST(LockstepTrainerTest, AResumedRunGivesTheRowsOfTheRunNotStopped) {
  const std::vector<std::string> overrides{"task=FetchPush",
                                           "train.cycles_per_epoch=2",
                                           "train.n_actors=2",
                                           "train.batches_per_cycle=3",
                                           "train.n_test_rollouts=2",
                                           "ddpg.hidden=32",
                                           "tda.enabled=true",
                                           "tda.r_target=0.05",
                                           "her.relay=true",
                                           "train.eval_every=200",
                                           "seed=5"};
  const auto with = [&](std::vector<std::string> extra) {
    auto o = overrides;
    o.insert(o.end(), extra.begin(), extra.end());
    return config::from_overrides(o);
  };
  const auto whole = temp_run("resume_whole"), stopped = temp_run("resume_stopped");
  LockstepTrainer(with({"train.epochs=3"}), whole.string()).run();
  LockstepTrainer(with({"train.epochs=2"}), stopped.string()).run();
  // A row after the checkpoint (as with train.checkpoint_every > 1) is dropped and redone.
  const std::string two_epochs = file_bytes(stopped / "progress.csv");
  std::ofstream(stopped / "progress.csv", std::ios::app)
      << two_epochs.substr(two_epochs.rfind('\n', two_epochs.size() - 2) + 1);

  LockstepTrainer resumed(with({"train.epochs=3"}), stopped.string(), /*resume=*/true);
  EXPECT_EQ(resumed.first_epoch(), 2);
  resumed.run();
  const std::string rows = progress_without_wall_time(whole);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + 3 * 2);  // two rounds per epoch
  EXPECT_EQ(progress_without_wall_time(stopped), rows);
  EXPECT_EQ(file_bytes(stopped / "checkpoints" / "learner.bin"), file_bytes(whole / "checkpoints" / "learner.bin"));
  EXPECT_EQ(config::load((stopped / "config.yaml").string()).train.epochs, 3);
  // Nothing left to do: the run ends at once, its rows as they were.
  LockstepTrainer(with({"train.epochs=3"}), stopped.string(), true).run();
  EXPECT_EQ(progress_without_wall_time(stopped), rows);
  for (const auto& d : {whole, stopped}) std::filesystem::remove_all(d);
}

// What cannot be resumed says why, names the file or the key, and leaves the run dir as it was.
TEST(LockstepTrainerTest, AResumeThatCannotGoOnIsRefusedWithItsReason) {
  const std::vector<std::string> overrides{"task=FetchReach",
                                           "train.epochs=1",
                                           "train.cycles_per_epoch=1",
                                           "train.n_actors=2",
                                           "train.batches_per_cycle=2",
                                           "train.n_test_rollouts=1",
                                           "ddpg.hidden=16"};
  const auto dir = temp_run("resume_refused");
  LockstepTrainer(config::from_overrides(overrides), dir.string()).run();
  const auto checkpoint = std::filesystem::path(LockstepTrainer::checkpoint_path(dir.string()));
  const std::string good = file_bytes(checkpoint), progress = file_bytes(dir / "progress.csv");
  const auto refusal = [&](const std::vector<std::string>& extra) {
    auto o = overrides;
    o.insert(o.end(), extra.begin(), extra.end());
    try {
      LockstepTrainer(config::from_overrides(o), dir.string(), true);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(resumed)");
  };
  const auto rewrite = [&](const std::string& bytes) { std::ofstream(checkpoint, std::ios::binary) << bytes; };

  EXPECT_NE(refusal({"ddpg.hidden=32"}).find("ddpg.hidden = 32: the run has 16"), std::string::npos);
  EXPECT_NE(refusal({"train.n_actors=3"}).find("train.n_actors"), std::string::npos);
  std::string flipped = good;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5a);
  rewrite(flipped);
  EXPECT_NE(refusal({}).find(checkpoint.string() + ": the trainer checkpoint's checksum does not match"),
            std::string::npos);
  rewrite(good.substr(0, good.size() - 100));
  EXPECT_NE(refusal({}).find("cut short"), std::string::npos);
  rewrite("");
  EXPECT_NE(refusal({}).find("not a TDAHER trainer checkpoint"), std::string::npos);
  std::filesystem::remove(checkpoint);
  EXPECT_NE(refusal({}).find("no trainer checkpoint to resume from"), std::string::npos);
  EXPECT_EQ(file_bytes(dir / "progress.csv"), progress);
  rewrite(good);
  EXPECT_EQ(refusal({"train.epochs=2"}), "(resumed)");
  std::filesystem::remove_all(dir);
}

// Two trainer checkpoints are kept: with the newest changed (or missing) a resume goes on from the
// one before, redoing the epoch after it, and still gives the rows of the run not stopped; with
// both broken it is refused naming both.
TEST(LockstepTrainerTest, AResumeFallsBackToThePreviousCheckpoint) {
  const std::vector<std::string> overrides{
      "task=FetchPush",          "train.cycles_per_epoch=1", "train.n_actors=2", "train.batches_per_cycle=2",
      "train.n_test_rollouts=1", "ddpg.hidden=16",           "tda.enabled=true", "seed=6"};
  const auto with = [&](const std::string& epochs) {
    auto o = overrides;
    o.push_back("train.epochs=" + epochs);
    return config::from_overrides(o);
  };
  const auto whole = temp_run("fallback_whole"), stopped = temp_run("fallback_stopped");
  LockstepTrainer(with("3"), whole.string()).run();
  LockstepTrainer(with("2"), stopped.string()).run();
  const auto newest = std::filesystem::path(LockstepTrainer::checkpoint_path(stopped.string()));
  const auto previous = std::filesystem::path(LockstepTrainer::previous_checkpoint_path(stopped.string()));
  ASSERT_TRUE(std::filesystem::exists(previous));
  std::string bytes = file_bytes(newest);
  bytes[bytes.size() / 3] = static_cast<char>(bytes[bytes.size() / 3] ^ 1);
  std::ofstream(newest, std::ios::binary) << bytes;

  LockstepTrainer resumed(with("3"), stopped.string(), true);
  EXPECT_EQ(resumed.first_epoch(), 1);  // from the first epoch's checkpoint
  resumed.run();
  EXPECT_EQ(progress_without_wall_time(stopped), progress_without_wall_time(whole));

  std::string broken = file_bytes(previous);
  broken.resize(broken.size() / 2);
  std::ofstream(previous, std::ios::binary) << broken;
  std::filesystem::remove(newest);
  try {
    LockstepTrainer(with("4"), stopped.string(), true);
    ADD_FAILURE() << "resumed from a missing and a cut-short checkpoint";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(newest.string() + ": no trainer checkpoint"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("and the previous one, " + previous.string() +
                                         ": the trainer checkpoint is cut short"),
              std::string::npos)
        << e.what();
  }
  for (const auto& d : {whole, stopped}) std::filesystem::remove_all(d);
}

// train.eval_every adds test rounds inside an epoch: a row after the first cycle that reaches
// each multiple and one at each epoch's end; eval_every of a whole epoch changes nothing.
TEST(LockstepTrainerTest, EvalEveryAddsTestRoundsInsideEpochs) {
  // A cycle is 2 workers x 2 episodes = 200 env steps; an epoch of 3 cycles is 600.
  const auto overrides = std::vector<std::string>{"task=FetchPush",
                                                  "train.epochs=2",
                                                  "train.cycles_per_epoch=3",
                                                  "train.n_actors=2",
                                                  "train.batches_per_cycle=2",
                                                  "train.n_test_rollouts=1",
                                                  "ddpg.hidden=16",
                                                  "tda.enabled=true"};
  const auto rows_with = [&](const std::string& eval_every) {
    auto o = overrides;
    o.push_back("train.eval_every=" + eval_every);
    LockstepTrainer trainer(config::from_overrides(o), "");
    trainer.run();
    return trainer.rows();
  };
  const auto per_epoch = rows_with("0"), whole_epoch = rows_with("600"), every_400 = rows_with("400");
  ASSERT_EQ(per_epoch.size(), 2u);
  ASSERT_EQ(whole_epoch.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(whole_epoch[i].env_steps, per_epoch[i].env_steps);
    EXPECT_EQ(whole_epoch[i].test_success_rate, per_epoch[i].test_success_rate);
    EXPECT_EQ(whole_epoch[i].critic_loss, per_epoch[i].critic_loss);
  }
  // Multiples of 400 are reached at 400 and 800 (after cycles 2 and 4), epochs end at 600, 1200.
  ASSERT_EQ(every_400.size(), 4u);
  const std::int64_t steps[] = {400, 600, 800, 1200};
  const int epochs[] = {0, 0, 1, 1};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(every_400[i].env_steps, steps[i]);
    EXPECT_EQ(every_400[i].epoch, epochs[i]);
    EXPECT_EQ(every_400[i].episodes, steps[i] / 50);
    EXPECT_EQ(every_400[i].updates, steps[i] / 200 * 2);
  }
  // The first row covers exactly the first 2 cycles: it equals the first row of a run whose
  // epochs are 2 cycles long (same policy, losses, train and test episodes).
  auto two_cycles = overrides;
  two_cycles[2] = "train.cycles_per_epoch=2";
  LockstepTrainer short_epochs(config::from_overrides(two_cycles), "");
  short_epochs.run();
  const experiment::EpochRow& first = short_epochs.rows()[0];
  EXPECT_EQ(every_400[0].env_steps, first.env_steps);
  EXPECT_EQ(every_400[0].critic_loss, first.critic_loss);
  EXPECT_EQ(every_400[0].train_success_rate, first.train_success_rate);
  EXPECT_EQ(every_400[0].test_mean_return, first.test_mean_return);
  EXPECT_EQ(every_400[0].aug_fraction, first.aug_fraction);
}

TEST(LockstepTrainerTest, WritesTheRunAndEvalLoadsItsCheckpoint) {
  const auto dir = temp_run("eval");
  LockstepTrainer trainer(
      config::from_overrides({"train.epochs=1", "train.cycles_per_epoch=2", "train.batches_per_cycle=2",
                              "ddpg.hidden=16", "train.max_env_steps=100"}),
      dir.string());
  trainer.run();
  EXPECT_TRUE(std::filesystem::exists(dir / "config.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "checkpoints" / "learner.bin"));
  EXPECT_EQ(trainer.rows().back().env_steps, 100);  // the step budget stopped the epoch early
  const config::RunConfig resolved = config::load((dir / "config.yaml").string());
  EXPECT_EQ(resolved.ddpg.hidden, 16);
  const double rate = experiment::evaluate_run(dir.string(), 3);
  EXPECT_GE(rate, 0.0);
  EXPECT_LE(rate, 1.0);
  // a checkpoint from another network size is refused, not misread
  std::ofstream(dir / "config.yaml") << "ddpg:\n  hidden: 32\n";
  EXPECT_THROW(experiment::evaluate_run(dir.string(), 1), std::runtime_error);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(experiment::evaluate_run(dir.string(), 1), std::runtime_error);
}

// RHER's relay: a reach update after each task update, on a 6-wide goal input; reproducible, and
// its checkpoint is what eval loads.
TEST(LockstepTrainerTest, RelayTakesAReachUpdateAfterEachTaskUpdate) {
  const auto dir = temp_run("relay");
  const std::vector<std::string> relay = {"task=FetchPush",
                                          "train.epochs=1",
                                          "train.cycles_per_epoch=2",
                                          "train.n_actors=1",
                                          "train.rollouts_per_actor=1",
                                          "train.batches_per_cycle=3",
                                          "train.n_test_rollouts=2",
                                          "ddpg.hidden=32",
                                          "tda.enabled=true",
                                          "her.relay=true"};
  LockstepTrainer a(config::from_overrides(relay), dir.string()), b(config::from_overrides(relay), "");
  a.run();
  b.run();
  EXPECT_EQ(a.ddpg().config().goal_dim, 6);
  EXPECT_EQ(a.rows().back().updates, 2 * 3 * 2);
  EXPECT_EQ(a.rows().back().critic_loss, b.rows().back().critic_loss);
  EXPECT_EQ(a.rows().back().q_mean, b.rows().back().q_mean);
  auto plain = relay;
  plain.back() = "her.relay=false";
  LockstepTrainer c(config::from_overrides(plain), "");
  c.run();
  EXPECT_EQ(c.rows().back().updates, 3 * 2);
  const double rate = experiment::evaluate_run(dir.string(), 2);
  EXPECT_GE(rate, 0.0);
  EXPECT_LE(rate, 1.0);
  std::filesystem::remove_all(dir);
}

// TDA at participation 0 draws from its own random stream only: the run is the HER run.
TEST(LockstepTrainerTest, TdaAtZeroParticipationIsExactlyHer) {
  const std::vector<std::string> base = {"task=FetchPush",
                                         "train.epochs=2",
                                         "train.cycles_per_epoch=2",
                                         "train.n_actors=2",
                                         "train.batches_per_cycle=4",
                                         "train.n_test_rollouts=2",
                                         "ddpg.hidden=32"};
  auto tda_off = base, tda_zero = base, tda_on = base;
  tda_zero.insert(tda_zero.end(), {"tda.enabled=true", "tda.schedule=constant", "tda.epsilon=0"});
  tda_on.insert(tda_on.end(), {"tda.enabled=true", "tda.schedule=constant", "tda.epsilon=1", "tda.copies=3"});
  LockstepTrainer her(config::from_overrides(tda_off), ""), zero(config::from_overrides(tda_zero), ""),
      on(config::from_overrides(tda_on), "");
  her.run();
  zero.run();
  on.run();
  for (std::size_t i = 0; i < her.rows().size(); ++i) {
    EXPECT_EQ(her.rows()[i].critic_loss, zero.rows()[i].critic_loss);
    EXPECT_EQ(her.rows()[i].q_mean, zero.rows()[i].q_mean);
    EXPECT_EQ(her.rows()[i].test_success_rate, zero.rows()[i].test_success_rate);
    EXPECT_EQ(zero.rows()[i].aug_fraction, 0.0);
    // eps 1, m 3: p = 3 / 4 of the sampled transitions, less the few whose action would not fit
    EXPECT_NEAR(on.rows()[i].aug_fraction, 0.75, 0.05);
    EXPECT_EQ(on.rows()[i].epsilon, 1.0);
    EXPECT_NE(her.rows()[i].critic_loss, on.rows()[i].critic_loss);
  }
}

// A target update after every batches_per_cycle-th step is the baselines' once-per-cycle update;
// a shorter interval moves the targets between the cycle's steps and so changes the run.
TEST(LockstepTrainerTest, TargetUpdateIntervalOfACycleIsTheDefault) {
  const std::vector<std::string> base = {"task=FetchPush",
                                         "train.epochs=2",
                                         "train.cycles_per_epoch=2",
                                         "train.n_actors=2",
                                         "train.batches_per_cycle=4",
                                         "train.n_test_rollouts=2",
                                         "ddpg.hidden=32"};
  auto per_cycle = base, every_four = base, every_two = base;
  every_four.push_back("ddpg.target_update_every=4");
  every_two.push_back("ddpg.target_update_every=2");
  LockstepTrainer a(config::from_overrides(per_cycle), ""), b(config::from_overrides(every_four), ""),
      c(config::from_overrides(every_two), "");
  a.run();
  b.run();
  c.run();
  ASSERT_EQ(a.rows().size(), 2u);
  for (std::size_t i = 0; i < a.rows().size(); ++i) {
    EXPECT_EQ(a.rows()[i].critic_loss, b.rows()[i].critic_loss);
    EXPECT_EQ(a.rows()[i].q_mean, b.rows()[i].q_mean);
    EXPECT_EQ(a.rows()[i].updates, c.rows()[i].updates);
  }
  // the first cycle's first two steps see the same targets either way; the rest do not
  EXPECT_NE(a.rows()[1].critic_loss, c.rows()[1].critic_loss);
}

}  // namespace
}  // namespace tdaher::train
