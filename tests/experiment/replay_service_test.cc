#include "tdaher/experiment/replay_service.h"
#include "tdaher/experiment/run_folder.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include "tdaher/envs/task.h"

namespace tdaher::experiment {
namespace {

using Added = ReplayService::Added;

// A FetchPush-shaped episode whose every value is `tag` plus noise, so the store's rows say which
// episode they came from.
replay::Episode episode(float tag, std::uint64_t seed = 1) {
  const int obs = envs::find_task("FetchPush")->obs_dim(), T = envs::kMaxEpisodeSteps;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> noise(0.0f, 0.01f);
  const auto fill = [&](std::size_t n) {
    std::vector<float> v(n);
    for (float& x : v) x = tag + noise(rng);
    return v;
  };
  return {fill(static_cast<std::size_t>((T + 1) * obs)), fill((T + 1) * 3u), fill(T * 3u), fill(T * 4u)};
}

config::RunConfig push_config(std::vector<std::string> more = {}) {
  std::vector<std::string> o = {"task=FetchPush",           "train.n_actors=2",          "train.rollouts_per_actor=2",
                                "train.cycles_per_epoch=2", "train.batches_per_cycle=3", "train.batch_size=16",
                                "tda.enabled=false"};
  o.insert(o.end(), more.begin(), more.end());
  return config::from_overrides(o);
}

// Lockstep: a cycle's episodes are held until every actor's are in, then stored in actor-id order,
// whatever order they came in; a repeat of an inserted cycle is stale; an unknown actor is refused.
TEST(ReplayServiceTest, LockstepInsertsACycleInActorOrderOnceEveryEpisodeIsIn) {
  const config::RunConfig c = push_config({"dds.schedule=lockstep"});
  ReplayService replay(replay_parts(c), node_schedule(c));
  EXPECT_EQ(replay.add(episode(1.0f), {1, 0, false}), Added::kHeld);  // actor 1 first
  EXPECT_EQ(replay.add(episode(1.1f), {1, 0, true}), Added::kHeld);
  EXPECT_EQ(replay.add(episode(0.0f), {0, 0, false}), Added::kHeld);
  EXPECT_EQ(replay.add(episode(9.0f), {0, 1, false}), Added::kHeld);  // the next cycle's, early
  EXPECT_FALSE(replay.start_cycle()) << "actor 0 has one of its two episodes in";
  EXPECT_EQ(replay.add(episode(0.1f), {0, 0, true}), Added::kHeld);
  EXPECT_EQ(replay.add(episode(5.0f), {1, 0, false}), Added::kStale) << "actor 1 already gave its two";
  EXPECT_THROW(replay.add(episode(0.0f), {2, 0, false}), std::invalid_argument);
  ASSERT_TRUE(replay.start_cycle());
  ASSERT_EQ(replay.store().size_episodes(), 4);
  const float* first_rows[] = {replay.store().o(0, 0), replay.store().o(1, 0), replay.store().o(2, 0),
                               replay.store().o(3, 0)};
  EXPECT_NEAR(first_rows[0][0], 0.0f, 0.02f);  // actor 0's episodes, as published
  EXPECT_NEAR(first_rows[1][0], 0.1f, 0.02f);
  EXPECT_NEAR(first_rows[2][0], 1.0f, 0.02f);  // then actor 1's
  EXPECT_NEAR(first_rows[3][0], 1.1f, 0.02f);
  EXPECT_EQ(replay.add(episode(0.0f), {0, 0, false}), Added::kStale) << "cycle 0 is being served";

  // The normaliser batch of the fresh episodes comes first: T transitions each, their successes.
  replay.grant(10);
  EXPECT_FALSE(replay.may_sample());
  ReplayBatch fresh;
  replay.normalizer_batch(fresh);
  EXPECT_EQ(fresh.transitions.size, 4 * envs::kMaxEpisodeSteps);
  EXPECT_EQ(fresh.episodes, 4);
  EXPECT_EQ(fresh.successes, 2);
  replay.normalizer_batch_sent();
  EXPECT_FALSE(replay.has_fresh());
  // Exactly batches_per_cycle batches, then the cycle is over whatever the credits left.
  for (int b = 0; b < 3; ++b) {
    ASSERT_TRUE(replay.may_sample()) << b;
    ReplayBatch b16;
    replay.next_batch(b16);
    EXPECT_EQ(b16.transitions.size, 16);
    EXPECT_EQ(replay.batch_sent(), b == 2);
  }
  EXPECT_FALSE(replay.may_sample());
  EXPECT_EQ(replay.credits(), 7);
  EXPECT_EQ(replay.cycle_version(), 1u);
  EXPECT_FALSE(replay.start_cycle()) << "cycle 1 has one episode of four";
}

// Async: every episode is stored at once; a training batch needs a credit, no fresh episodes,
// and the rate limiter's leave; inserts stop being accepted when they run ahead of samples.
TEST(ReplayServiceTest, AsyncServesAgainstCreditsAndTheRateLimiter) {
  ReplayBatch scratch;  // batches the test does not look at
  // 2 samples per inserted transition, sampling from 100 transitions (2 episodes), error buffer 64
  const config::RunConfig c =
      push_config({"dds.samples_per_insert=2", "dds.min_replay_size=100", "dds.error_buffer=64"});
  ReplayService replay(replay_parts(c), node_schedule(c));
  EXPECT_EQ(replay.add(episode(0.0f), {5, 0, false}), Added::kStored);
  replay.normalizer_batch(scratch);
  replay.normalizer_batch_sent();
  replay.grant(100);
  EXPECT_FALSE(replay.may_sample()) << "below min_replay_size";
  EXPECT_TRUE(replay.accepting_inserts());
  replay.add(episode(1.0f), {6, 0, true});
  EXPECT_FALSE(replay.may_sample()) << "the fresh episode is not yet normalised";
  ReplayBatch fresh;
  replay.normalizer_batch(fresh);
  EXPECT_EQ(fresh.successes, 1);
  replay.normalizer_batch_sent();
  // Reverb's SampleToInsertRatio: at min_replay_size the samples may run error_buffer ahead of
  // spi x (inserted - min_size) = 0, i.e. 64 transitions = 4 batches of 16.
  int served = 0;
  while (replay.may_sample() && served < 100) {
    replay.next_batch(scratch);
    replay.batch_sent();
    ++served;
  }
  EXPECT_EQ(served, 4);
  EXPECT_EQ(replay.credits(), 100 - served);
  // No samples for a while: inserts run ahead until the actors must pause.
  int inserted = 0;
  while (replay.accepting_inserts() && inserted < 10) {
    replay.add(episode(2.0f), {7, 0, false});
    ++inserted;
  }
  // inserts pass while spi x inserted - sampled <= spi x min_size + error_buffer = 264:
  // 2 x 150 - 64 = 236 passes, 2 x 200 - 64 = 336 does not
  EXPECT_EQ(inserted, 1);
  EXPECT_FALSE(replay.accepting_inserts());
  replay.normalizer_batch(scratch);
  replay.normalizer_batch_sent();
  replay.forget_credits();
  EXPECT_FALSE(replay.may_sample()) << "a new learner's credits only";
}

// Each eval round moves eps (reward schedule: it falls once success passes r_target), and in
// lockstep an epoch's first cycle waits for the previous epoch's round.
TEST(ReplayServiceTest, EvalRoundsMoveEpsAndGateTheNextEpoch) {
  ReplayBatch scratch;  // batches the test does not look at
  const config::RunConfig c = push_config({"dds.schedule=lockstep", "tda.enabled=true", "train.cycles_per_epoch=1"});
  ReplayService replay(replay_parts(c), node_schedule(c));
  EXPECT_DOUBLE_EQ(replay.epsilon(), 1.0);
  const auto cycle = [&](std::uint32_t v) {
    for (std::uint32_t a = 0; a < 2; ++a) {
      for (int r = 0; r < 2; ++r) replay.add(episode(0.5f, v * 4 + a * 2 + r), {a, v, false});
    }
  };
  cycle(0);
  ASSERT_TRUE(replay.start_cycle());
  replay.normalizer_batch(scratch);
  replay.normalizer_batch_sent();
  replay.grant(3);
  for (int b = 0; b < 3; ++b) {
    replay.next_batch(scratch);
    EXPECT_FLOAT_EQ(scratch.epsilon, 1.0f);
    replay.batch_sent();
  }
  cycle(1);
  EXPECT_FALSE(replay.start_cycle()) << "epoch 1 starts after epoch 0's round";
  replay.observe(/*success_rate=*/1.0, /*mean_return=*/-3.0);
  EXPECT_LT(replay.epsilon(), 1.0) << "success 1.0 > r_target 0.7";
  EXPECT_EQ(replay.rounds_observed(), 1);
  EXPECT_TRUE(replay.start_cycle());
}

// A saved service loads into a fresh one that makes the same next batch, and a damaged file is
// refused with its name and why.
TEST(ReplayServiceTest, SaveThenLoadGivesTheSameNextBatch) {
  ReplayBatch scratch;  // batches the test does not look at
  const config::RunConfig c = push_config({"tda.enabled=true"});
  const NodeSchedule s = node_schedule(c);
  ReplayService a(replay_parts(c), s);
  for (int e = 0; e < 6; ++e)
    a.add(episode(0.2f * static_cast<float>(e), static_cast<std::uint64_t>(e)), {0, 0, e % 2 == 0});
  a.normalizer_batch(scratch);
  a.normalizer_batch_sent();
  a.observe(0.9, -5.0);
  a.grant(2);
  a.next_batch(scratch);
  a.batch_sent();
  const auto dir = std::filesystem::temp_directory_path() / ("tdaher_replay_service_" + std::to_string(::getpid()));
  const std::string path = ReplayService::checkpoint_path(dir.string());
  a.save_file(path);
  ReplayService b(replay_parts(c), s);
  b.load_file(path);
  EXPECT_EQ(b.store().size_episodes(), 6);
  EXPECT_EQ(b.rounds_observed(), 1);
  EXPECT_DOUBLE_EQ(b.epsilon(), a.epsilon());
  b.grant(1);
  ASSERT_TRUE(a.may_sample());
  ASSERT_TRUE(b.may_sample());
  ReplayBatch next_a, next_b;
  a.next_batch(next_a);
  b.next_batch(next_b);
  EXPECT_EQ(next_a.transitions.o, next_b.transitions.o);
  EXPECT_EQ(next_a.transitions.g, next_b.transitions.g);
  EXPECT_EQ(next_a.transitions.r, next_b.transitions.r);
  EXPECT_EQ(next_a.augmented, next_b.augmented);

  // one changed byte, then a file cut short: refused, and the service keeps what it had
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto refusal = [&](const std::string& damaged) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
    ReplayService c2(replay_parts(c), s);
    try {
      c2.load_file(path);
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(c2.store().size_episodes(), 0);
      return std::string(e.what());
    }
    return std::string("loaded");
  };
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x20;
  EXPECT_NE(refusal(flipped).find(path + ": the replay checkpoint's checksum does not match"), std::string::npos);
  EXPECT_NE(refusal(bytes.substr(0, bytes.size() / 3)).find("the replay checkpoint is cut short"), std::string::npos);
  EXPECT_NE(refusal("").find("not a TDAHER replay checkpoint"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Each save keeps the one it replaces: a damaged newest checkpoint falls back to it, saying why;
// when both are damaged the previous one is named.
TEST(ReplayServiceTest, ADamagedCheckpointFallsBackToThePreviousOne) {
  const config::RunConfig c = push_config({});
  const NodeSchedule s = node_schedule(c);
  const auto dir = std::filesystem::temp_directory_path() / ("tdaher_replay_prev_" + std::to_string(::getpid()));
  const std::string path = ReplayService::checkpoint_path(dir.string());
  ReplayService a(replay_parts(c), s);
  for (int e = 0; e < 3; ++e)
    a.add(episode(0.1f * static_cast<float>(e), static_cast<std::uint64_t>(e)), {0, 0, false});
  a.save_file(path);  // 3 episodes
  for (int e = 3; e < 5; ++e)
    a.add(episode(0.1f * static_cast<float>(e), static_cast<std::uint64_t>(e)), {0, 0, false});
  a.save_file(path);  // 5 episodes; the 3-episode one is PATH.prev
  ASSERT_TRUE(std::filesystem::exists(previous_path(path)));
  const auto damage = [](const std::string& file) {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  };
  damage(path);
  ReplayService b(replay_parts(c), s);
  const std::string warning = b.load_file(path);
  EXPECT_EQ(b.store().size_episodes(), 3);
  EXPECT_NE(warning.find(path + ": the replay checkpoint's checksum does not match"), std::string::npos) << warning;
  EXPECT_NE(warning.find("resumed from the previous checkpoint " + previous_path(path)), std::string::npos) << warning;
  damage(previous_path(path));
  ReplayService d(replay_parts(c), s);
  try {
    d.load_file(path);
    ADD_FAILURE() << "two damaged checkpoints loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(previous_path(path) + ": "), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tdaher::experiment
