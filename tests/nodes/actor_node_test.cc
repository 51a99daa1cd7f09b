// The actor node refuses weights it must not act on (a NaN, a zero normaliser stddev), whoever
// sent them: each is dropped and counted, and the workers go on with the policy they had, as the
// version their episodes carry shows. Domain 116.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/nodes/actor_node.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using test::eventually;

TEST(ActorNodeTest, RefusesNonFiniteWeightsAndKeepsItsPolicy) {
  const std::string run = dds::test::unique_run("actor_node");
  NodeOptions o;
  o.config = config::from_overrides({"task=FetchReach", "dds.domain_id=116"});
  o.run = run;
  std::atomic<bool> stop{false};
  o.stop = &stop;
  o.verbose = false;
  ActorNode node(o, /*first_id=*/0, /*count=*/1);
  std::thread actor([&] { node.run(); });
  struct StopAndJoin {  // however the test ends
    std::atomic<bool>& stop;
    std::thread& actor;
    ~StopAndJoin() {
      stop = true;
      actor.join();
      dds::test::remove_leftover_shm(116);
    }
  } stop_and_join{stop, actor};

  {
    dds::Participant p(participant_options(o.config, run));
    auto weights = p.writer<dds::PolicyWeights>();
    auto episodes = p.reader<dds::Episode>();
    ASSERT_TRUE(weights.wait_for_matched(1, dds::test::kMatchTimeout));
    learner::Ddpg ddpg(experiment::ddpg_config(o.config));
    const std::vector<float> good = ddpg.policy_parameters();
    const std::uint64_t id = default_run_id(run);  // the node was started without --run-id
    ASSERT_TRUE(weights.write({run, id, 1, good}));
    // the worker picks version 1 up between episodes
    dds::Episode e;
    ASSERT_TRUE(eventually([&] { return episodes.take(e, 10ms) && e.policy_version == 1; }, 30s));

    std::vector<float> nan = good, zeros(good.size(), 0.0f);
    nan[7] = std::nanf("");
    // one at a time: the weights topic keeps only the newest sample (keep-last 1)
    const auto& drops = node.counters().drops;
    ASSERT_TRUE(weights.write({run, id, 2, nan}));
    ASSERT_TRUE(eventually([&] { return drops.invalid.load() >= 1; }, 10s)) << "NaN weights not dropped";
    ASSERT_TRUE(weights.write({run, id, 3, zeros}));
    ASSERT_TRUE(eventually([&] { return drops.invalid.load() >= 2; }, 10s)) << "all-zero weights not dropped";
    // Good weights of another run instance, however new, and an old version of ours.
    ASSERT_TRUE(weights.write({run, id ^ 1, 1000, good}));
    ASSERT_TRUE(eventually([&] { return drops.foreign.load() >= 1; }, 10s)) << "another instance's weights not dropped";
    ASSERT_TRUE(weights.write({run, id, 1, good}));
    ASSERT_TRUE(eventually([&] { return drops.unexpected.load() >= 1; }, 10s)) << "an old version not dropped";
    // Episodes after the refused broadcasts still come from version 1.
    int after = 0;
    ASSERT_TRUE(eventually(
        [&] {
          while (episodes.take(e, 0ms)) {
            EXPECT_EQ(e.policy_version, 1u);
            ++after;
          }
          return after >= 2;
        },
        30s));
    EXPECT_EQ(drops.total(), 4);
  }
}

}  // namespace
}  // namespace tdaher::nodes
