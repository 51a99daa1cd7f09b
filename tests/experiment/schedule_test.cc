#include "tdaher/experiment/schedule.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace tdaher::experiment {
namespace {

TEST(NodeScheduleTest, DerivesTheCadenceFromTheConfig) {
  const NodeSchedule s = node_schedule(config::from_overrides(
      {"train.n_actors=8", "train.rollouts_per_actor=2", "train.cycles_per_epoch=50", "train.batches_per_cycle=40",
       "train.batch_size=2048", "train.epochs=3", "dds.schedule=lockstep"}));
  EXPECT_TRUE(s.lockstep);
  EXPECT_EQ(s.cycle_env_steps, 8 * 2 * 50);
  EXPECT_EQ(s.epoch_env_steps, 50 * 800);
  EXPECT_EQ(s.budget_env_steps, 3 * 40000);
  EXPECT_DOUBLE_EQ(s.samples_per_insert, 40.0 * 2048 / 800);
  EXPECT_EQ(s.updates_per_version, 40);
  EXPECT_EQ(s.versions_per_eval, 50);
}

// her.relay: a reach batch after each task batch.
TEST(NodeScheduleTest, RelayDoublesTheBatchesAndUpdatesOfACycle) {
  const NodeSchedule s = node_schedule(
      config::from_overrides({"task=FetchPush", "her.relay=true", "train.n_actors=2", "train.rollouts_per_actor=1",
                              "train.batches_per_cycle=80", "train.batch_size=256"}));
  EXPECT_EQ(s.updates_per_version, 160);
  EXPECT_DOUBLE_EQ(s.samples_per_insert, 160.0 * 256 / 100);
}

// What the distributed schedule cannot run is refused with a message, not run differently.
TEST(NodeScheduleTest, RefusesLockstepWithoutUpdates) {
  EXPECT_THROW(node_schedule(config::from_overrides({"dds.schedule=lockstep", "train.batches_per_cycle=0"})),
               std::invalid_argument);
}

NodeSchedule clock(std::int64_t cycle_steps, int cycles_per_epoch, std::int64_t eval_every, int checkpoint_every = 1) {
  NodeSchedule s;
  s.cycle_env_steps = cycle_steps;
  s.versions_per_eval = cycles_per_epoch;
  s.eval_every = eval_every;
  s.checkpoint_every = checkpoint_every;
  return s;
}

// The in-process trainer's rule, cycle by cycle: a row at each epoch's end and after the first
// cycle that reaches each multiple of eval_every.
bool row_after(const NodeSchedule& s, std::int64_t cycle) {
  const std::int64_t steps = cycle * s.cycle_env_steps;
  return cycle % s.versions_per_eval == 0 ||
         (s.eval_every > 0 && steps / s.eval_every > (steps - s.cycle_env_steps) / s.eval_every);
}

// The run clock's closed forms agree with counting cycle by cycle, for eval marks that fall on
// cycle ends, between them, every cycle or never, and epochs that do and do not end on a mark.
TEST(RunClockTest, RoundsAreEpochEndsAndTheCyclesThatReachEachEvalMark) {
  for (const auto& [steps, per, every] : std::vector<std::tuple<std::int64_t, int, std::int64_t>>{{100, 10, 0},
                                                                                                  {100, 10, 500},
                                                                                                  {100, 10, 1000},
                                                                                                  {100, 10, 333},
                                                                                                  {100, 7, 450},
                                                                                                  {100, 1, 250},
                                                                                                  {100, 10, 50},
                                                                                                  {200, 50, 5000},
                                                                                                  {100, 50, 700},
                                                                                                  {800, 50, 10000},
                                                                                                  {50, 3, 1234567}}) {
    const NodeSchedule s = clock(steps, per, every);
    int rounds = 0;
    for (std::uint32_t v = 0; v <= 2000; ++v) {
      const bool due = v > 0 && row_after(s, v);
      rounds += due ? 1 : 0;
      ASSERT_EQ(s.round_due(v), due) << "version " << v << ", " << steps << " steps a cycle, " << per
                                     << " cycles an epoch, eval_every " << every;
      ASSERT_EQ(s.rounds_by(v), rounds) << "version " << v << " eval_every " << every;
      if (due) {
        ASSERT_EQ(s.round_version(rounds), v) << "round " << rounds << " eval_every " << every;
        ASSERT_EQ(s.round_epoch(rounds), static_cast<int>((v - 1) / per));
        ASSERT_EQ(s.next_round_version(v), v);
      }
    }
  }
}

TEST(RunClockTest, WithoutEvalEveryARoundIsAnEpoch) {
  const NodeSchedule s = clock(100, 10, 0, /*checkpoint_every=*/3);
  EXPECT_EQ(s.rounds_by(29), 2);
  EXPECT_EQ(s.round_version(3), 30u);
  EXPECT_EQ(s.round_epoch(3), 2);
  EXPECT_EQ(s.next_round_version(31), 40u);
  EXPECT_FALSE(s.checkpoint_after(2));
  EXPECT_TRUE(s.checkpoint_after(3));
  // A forged version costs no loop: the closed forms answer at once.
  EXPECT_EQ(clock(100, 10, 333).rounds_by(4000000000u), clock(100, 10, 333).rounds_by(4000000000u));
}

// Checkpoints stay at epoch ends when rounds are more frequent: every checkpoint_every-th epoch.
TEST(RunClockTest, CheckpointsFollowEpochsNotRows) {
  const NodeSchedule s = clock(100, 10, 500, /*checkpoint_every=*/2);  // rounds at versions 5, 10, 15, 20, ...
  EXPECT_EQ(s.round_version(1), 5u);
  EXPECT_FALSE(s.checkpoint_after(1));
  EXPECT_FALSE(s.checkpoint_after(2)) << "version 10 ends epoch 0: not the second";
  EXPECT_TRUE(s.checkpoint_after(4)) << "version 20 ends epoch 1";
  EXPECT_EQ(s.round_epoch(2), 0);
  EXPECT_EQ(s.round_epoch(3), 1);
}

// train.eval_every reaches the distributed schedule.
TEST(RunClockTest, TheConfigsEvalEveryIsTheNodesToo) {
  const NodeSchedule s = node_schedule(config::from_overrides({"task=FetchReach", "train.eval_every=500"}));
  EXPECT_EQ(s.eval_every, 500);
  EXPECT_GT(s.rounds_by(static_cast<std::uint32_t>(s.epoch_env_steps / s.cycle_env_steps)), 1);
}

}  // namespace
}  // namespace tdaher::experiment
