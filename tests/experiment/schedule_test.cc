#include "tdaher/experiment/schedule.h"

#include <gtest/gtest.h>

#include <stdexcept>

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
  const NodeSchedule s = node_schedule(config::from_overrides(
      {"task=FetchPush", "her.relay=true", "train.n_actors=2", "train.rollouts_per_actor=1", "train.batches_per_cycle=80",
       "train.batch_size=256"}));
  EXPECT_EQ(s.updates_per_version, 160);
  EXPECT_DOUBLE_EQ(s.samples_per_insert, 160.0 * 256 / 100);
}

// What only the in-process trainer does is refused with a message, not run differently.
TEST(NodeScheduleTest, RefusesInProcessOnlyOptions) {
  EXPECT_THROW(node_schedule(config::from_overrides({"train.eval_every=1000"})), std::invalid_argument);
  EXPECT_THROW(node_schedule(config::from_overrides({"dds.schedule=lockstep", "train.batches_per_cycle=0"})),
               std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::experiment
