// The actor node refuses weights it must not act on (a NaN, a zero normaliser stddev), whoever
// sent them: each is dropped and counted, and the workers go on with the policy they had, as the
// version their episodes carry shows (domain 116). An actor process whose weights stop coming
// once the learner's writer is gone, while another writer is matched, or while a second writer is
// matched beside it, exits to be restarted (domains 160, 161, 223 and 224).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher_process.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/nodes/actor_node.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/run_id.h"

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
    auto flow = p.writer<dds::FlowControl>();  // as the replay: async actors wait for its word
    ASSERT_TRUE(weights.wait_for_matched(1, dds::test::kMatchTimeout));
    learner::Ddpg ddpg(experiment::ddpg_config(o.config));
    const std::vector<float> good = ddpg.policy_parameters();
    const std::uint64_t id = default_run_id(run);  // the node was started without --run-id
    ASSERT_TRUE(flow.write({run, id, true, 0, 0}));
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

// Fast DDS 2.9's data-sharing reader can stop delivering for good after its writer's process dies
// (docs/distributed.md). That hang cannot be called up at will, so the actor's way out is shown
// with what it looks like from the actor: the learner's writer gone, another writer matched, and no
// weights from anyone. A quiet but live learner and a dead learner without a successor are not
// reasons to exit; a matched writer that sends nothing for dds.weights_timeout is.
// beside_a_live_learner: the silent successor is matched while the learner's writer still lives
// (a reader stuck on a dead learner's writer may go on seeing it alive): with two writers matched
// and nothing taken for the timeout, the actor exits as well.
void expect_an_actor_without_weights_to_exit(const std::string& vendor, int domain,
                                             bool beside_a_live_learner = false) {
  constexpr auto kTimeout = 3s;
  test::Scratch scratch("weights_timeout_" + vendor, domain);
  const std::string run = dds::test::unique_run("weights_timeout");
  const std::vector<std::string> sets = {"dds.domain_id=" + std::to_string(domain),
                                         "dds.weights_timeout=" + std::to_string(kTimeout.count()),
                                         "dds.vendor=" + vendor};
  const config::RunConfig c = config::load(TDAHER_CONFIG_DIR "/fetch_reach.yaml", sets);
  dds::Participant learner(participant_options(c, run));
  auto weights = std::make_unique<dds::Writer<dds::PolicyWeights>>(learner.writer<dds::PolicyWeights>());
  auto episodes = learner.reader<dds::Episode>();  // the actor publishes once a replay is matched
  auto flow = learner.writer<dds::FlowControl>();  // and steps once the replay lets it (transient-local)
  ASSERT_TRUE(flow.write({run, default_run_id(run), true, 0, 0}));

  const std::filesystem::path log = scratch.dir / "actor.log";
  test::Process actor({"actor", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--run", run, "--count", "1",
                       "--set", sets[0], "--set", sets[1], "--set", sets[2]},
                      log);
  ASSERT_TRUE(actor.started());
  ASSERT_TRUE(weights->wait_for_matched(1, dds::test::scaled(dds::test::kMatchTimeout)))
      << test::read_file(log.string());
  learner::Ddpg ddpg(experiment::ddpg_config(c));
  ASSERT_TRUE(weights->write({run, default_run_id(run), 1, ddpg.policy_parameters()}));
  dds::Episode e;
  ASSERT_TRUE(eventually([&] { return episodes.take(e, 10ms) && e.policy_version == 1; }, dds::test::scaled(60s)))
      << "the actor never acted on version 1\n"
      << test::read_file(log.string());

  // A live learner that writes nothing for twice the timeout (a long epoch, a stall): no exit.
  std::this_thread::sleep_for(2 * kTimeout);
  ASSERT_TRUE(actor.running()) << test::read_file(log.string());
  if (!beside_a_live_learner) {
    // The learner's writer gone and none other there: nothing but a successor to wait for.
    weights.reset();
    std::this_thread::sleep_for(2 * kTimeout);
    ASSERT_TRUE(actor.running()) << test::read_file(log.string());
  }

  // A successor's writer is matched, but no weights come through: the reader is as good as stuck.
  dds::Participant successor(participant_options(c, run));
  // (Not waited for on this side: the actor may see the match, and exit, first.)
  const auto created = std::chrono::steady_clock::now();
  auto silent = successor.writer<dds::PolicyWeights>();
  const int code = actor.wait(30s);
  const double after = std::chrono::duration<double>(std::chrono::steady_clock::now() - created).count();
  const std::string text = test::read_file(log.string());
  EXPECT_EQ(code, kExitWeightsReaderStuck) << text;
  EXPECT_NE(text.find("the weights reader took nothing for"), std::string::npos) << text;
  EXPECT_NE(text.find("exiting (code 75) to be restarted"), std::string::npos) << text;
  EXPECT_NE(text.find(beside_a_live_learner ? "since its last sample, while 2 weights writer(s) are matched"
                                            : "since the learner's writer was last alive"),
            std::string::npos)
      << text;
  std::printf("%s: the actor exited %.1f s after a silent successor's writer was created (code %d)\n", vendor.c_str(),
              after, code);
}

TEST(ActorNodeTest, AnActorWhoseWeightsStopWhileAWriterIsMatchedExitsToBeRestartedWithFastDds) {
  expect_an_actor_without_weights_to_exit("fastdds", 160);
}

TEST(ActorNodeTest, AnActorWhoseWeightsStopWhileAWriterIsMatchedExitsToBeRestartedWithCycloneDds) {
  expect_an_actor_without_weights_to_exit("cyclonedds", 161);
}

TEST(ActorNodeTest, AnActorWhoseWeightsStopWhileASecondWriterIsMatchedExitsToBeRestartedWithFastDds) {
  expect_an_actor_without_weights_to_exit("fastdds", 223, /*beside_a_live_learner=*/true);
}

TEST(ActorNodeTest, AnActorWhoseWeightsStopWhileASecondWriterIsMatchedExitsToBeRestartedWithCycloneDds) {
  expect_an_actor_without_weights_to_exit("cyclonedds", 224, /*beside_a_live_learner=*/true);
}

}  // namespace
}  // namespace tdaher::nodes
