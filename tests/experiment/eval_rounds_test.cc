// experiment::EvalRounds: the rounds of EvalResults that a distributed run's learner, replay and
// monitor count (fuzzed with the wire's values by fuzz/wire_fuzz.cc).
#include "tdaher/experiment/eval_rounds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tdaher/config/config.h"

namespace tdaher::experiment {
namespace {

// A schedule whose rounds are every `versions` versions (epochs of that many cycles).
NodeSchedule every(int versions) {
  NodeSchedule s;
  s.versions_per_eval = versions;
  return s;
}

TEST(EvalRoundsTest, ClosesARoundWhenAllActorsReportedOrALaterRoundStarted) {
  EvalRounds rounds(every(10), 2);
  rounds.add({0, 10, 10, 1.0f, -5.0f});
  EXPECT_TRUE(rounds.take_complete().empty());
  rounds.add({0, 10, 10, 0.0f, -50.0f});  // the same actor again (a restart): ignored
  EXPECT_TRUE(rounds.take_complete().empty());
  rounds.add({1, 12, 10, 0.5f, -20.0f});
  auto done = rounds.take_complete();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].round, 1);
  EXPECT_DOUBLE_EQ(done[0].success_rate(), 0.75);
  rounds.add({0, 20, 10, 1.0f, -5.0f});
  rounds.add({1, 31, 10, 1.0f, -5.0f});  // round 3 began: round 2 closes with one actor
  done = rounds.take_complete();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].round, 2);
  EXPECT_EQ(rounds.take_complete(/*flush=*/true).size(), 1u);
}

// A round waits for the actors that run it: async, the first train.n_actors of the run's actors
// (FetchReach's one worker: actor 0 alone, however many actors); lockstep, the n_actors workers.
TEST(EvalRoundsTest, TheActorsOfARoundAreTheConfigsWorkers) {
  const auto schedule = [](const std::string& mode, int n_actors) {
    return node_schedule(config::from_overrides(
        {"task=FetchReach", "train.n_actors=" + std::to_string(n_actors), "dds.schedule=" + mode}));
  };
  EXPECT_EQ(eval_actors(schedule("async", 1), 8), 1);
  EXPECT_EQ(eval_actors(schedule("async", 8), 8), 8);
  EXPECT_EQ(eval_actors(schedule("async", 8), 2), 2) << "fewer actors than workers: each runs its own round";
  EXPECT_EQ(eval_actors(schedule("lockstep", 8), 8), 8);
}

TEST(EvalRoundsTest, RefusesResultsThatCannotBeTheRuns) {
  EvalRounds rounds(every(10), 2);
  EXPECT_FALSE(rounds.add({2, 10, 10, 1.0f, -5.0f})) << "actor id 2 of a 2-actor run";
  EXPECT_FALSE(rounds.add({0, 99990, 10, 1.0f, -5.0f}, /*newest_version=*/10)) << "a version not published";
  EXPECT_FALSE(rounds.add({0, 10, 10, 1.5f, -5.0f})) << "a success rate above 1";
  EXPECT_FALSE(rounds.add({0, 10, 10, 0.5f, std::nanf("")})) << "a NaN return";
  EXPECT_TRUE(rounds.take_complete(/*flush=*/true).empty()) << "a refused result was kept";
  EXPECT_TRUE(rounds.add({1, 10, 10, 1.0f, -5.0f}, 10));
  EXPECT_EQ(rounds.take_complete(true).size(), 1u);
}

}  // namespace
}  // namespace tdaher::experiment
