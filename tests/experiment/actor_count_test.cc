#include "tdaher/experiment/actor_count.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tdaher::experiment {
namespace {

// FetchPush fast: 2 workers, 160 updates of 256 per 100 env steps (1.6 per env step).
NodeSchedule push_fast() {
  return node_schedule(
      config::from_overrides({"task=FetchPush", "her.relay=true", "train.n_actors=2", "train.rollouts_per_actor=1",
                              "train.batches_per_cycle=80", "train.batch_size=256"}));
}

TEST(AutoActorCountTest, ALearnerBoundRunGetsTheWorkersThatRunItsTestRounds) {
  // This 2-core host: 1.2 ms an update wants 520 env steps a second; an actor gives 2,700.
  EXPECT_EQ(auto_actor_count(push_fast(), 256, {0.0012, 0.00037}).actors, 2);
}

TEST(AutoActorCountTest, AFastLearnerGetsTheActorsItsDemandNeedsUpToEight) {
  // 0.05 ms an update: 12,500 env steps a second, 2 x 12,500 / 2,700 = 9.25 -> capped at 8.
  EXPECT_EQ(auto_actor_count(push_fast(), 256, {0.00005, 0.00037}).actors, kMaxAutoActors);
  // 0.2 ms: 3,125 a second, 2 x 3,125 x 0.37 ms = 2.3 -> 3.
  EXPECT_EQ(auto_actor_count(push_fast(), 256, {0.0002, 0.00037}).actors, 3);
}

TEST(AutoActorCountTest, TheTestRoundWorkersAreTheFloorEvenAboveEight) {
  const NodeSchedule ten = node_schedule(config::from_overrides({"train.n_actors=10"}));
  EXPECT_EQ(auto_actor_count(ten, 256, {0.01, 0.00037}).actors, 10);
}

TEST(AutoActorCountTest, RatesThatAreNotPositiveAreRefused) {
  EXPECT_THROW(auto_actor_count(push_fast(), 256, {0.0, 0.00037}), std::invalid_argument);
  EXPECT_THROW(auto_actor_count(push_fast(), 256, {0.001, std::nan("")}), std::invalid_argument);
  EXPECT_THROW(auto_actor_count(push_fast(), 0, {0.001, 0.00037}), std::invalid_argument);
}

// A real learner and a real env on this host: both rates measured, positive and plausible.
TEST(AutoActorCountTest, MeasuresTheUpdateAndTheEnvStepOnThisHost) {
  const config::RunConfig c = config::from_overrides(
      {"task=FetchReach", "ddpg.hidden=64", "train.batch_size=128", "ddpg.threads=1", "train.n_actors=1"});
  const HostRates rates = measure_host_rates(c);
  EXPECT_GT(rates.update_s, 1e-6);
  EXPECT_LT(rates.update_s, 1.0);
  EXPECT_GT(rates.env_step_s, 1e-6);  // 20 MuJoCo steps: about 0.2 ms here
  EXPECT_LT(rates.env_step_s, 1.0);
  const int n = auto_actor_count(node_schedule(c), c.train.batch_size, rates).actors;
  EXPECT_GE(n, 1);
  EXPECT_LE(n, kMaxAutoActors);
}

}  // namespace
}  // namespace tdaher::experiment
