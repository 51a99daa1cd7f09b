#include "tdaher/experiment/actor_loop.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tdaher/experiment/builders.h"

namespace tdaher::experiment {
namespace {

// "e3": an episode acted with version 3; "t3": an eval report of version 3.
std::string event(char kind, std::uint32_t version) {
  std::string s(1, kind);
  s += std::to_string(version);
  return s;
}

// What an actor loop sent, in order.
struct Recorded {
  std::vector<std::string> events;
  std::vector<std::uint64_t> seqs;
  ActorSinks sinks() {
    return {[this](int, std::uint64_t seq, std::uint32_t v, actor::EpisodeResult e) {
              EXPECT_EQ(e.episode.u.size(), 50u * 4u);
              events.push_back(event('e', v));
              seqs.push_back(seq);
            },
            [this](const EvalReport& r) {
              EXPECT_EQ(r.episodes, 2);
              EXPECT_EQ(r.returns.size(), 2u);
              events.push_back(event('t', r.policy_version));
            }};
  }
};

config::RunConfig reach(const std::string& schedule) {
  return config::from_overrides({"task=FetchReach", "ddpg.hidden=16", "train.n_actors=2", "train.rollouts_per_actor=2",
                                 "train.cycles_per_epoch=3", "train.n_test_rollouts=2", "dds.schedule=" + schedule});
}

std::shared_ptr<const PolicyWeights> weights(const config::RunConfig& c, std::uint32_t version) {
  return std::make_shared<const PolicyWeights>(PolicyWeights{version, learner::Ddpg(ddpg_config(c)).policy_parameters()});
}

// Lockstep: nothing before the first weights; each version once: an eval first when it starts a
// round (3, 6, ...), then rollouts_per_actor episodes acted with it.
TEST(ActorLoopTest, LockstepEvaluatesAtRoundStartsThenCollectsOncePerVersion) {
  const config::RunConfig c = reach("lockstep");
  ActorLoop loop(c, node_schedule(c), 1, stream_seed(0, kWorkerStreams + 1));
  Recorded out;
  EXPECT_FALSE(loop.step(nullptr, false, out.sinks()));
  EXPECT_TRUE(loop.step(weights(c, 0), false, out.sinks()));
  EXPECT_FALSE(loop.step(weights(c, 0), false, out.sinks())) << "version 0 was collected";
  for (std::uint32_t v = 1; v <= 3; ++v) EXPECT_TRUE(loop.step(weights(c, v), false, out.sinks()));
  EXPECT_EQ(out.events, (std::vector<std::string>{"e0", "e0", "e1", "e1", "e2", "e2", "t3", "e3", "e3"}));
  EXPECT_EQ(out.seqs, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7}));
}

// The in-process trainer's worker i and the lockstep node's actor i are one loop: the same episodes.
TEST(ActorLoopTest, CollectIsTheEpisodesStepPublishes) {
  const config::RunConfig c = reach("lockstep");
  ActorLoop stepped(c, node_schedule(c), 0, 42), called(c, node_schedule(c), 0, 42);
  std::vector<actor::EpisodeResult> sent;
  const ActorSinks sinks{[&](int, std::uint64_t, std::uint32_t, actor::EpisodeResult e) { sent.push_back(std::move(e)); },
                         [](const EvalReport&) {}};
  stepped.step(weights(c, 0), false, sinks);
  called.set_policy(*weights(c, 0));
  const std::vector<actor::EpisodeResult> collected = called.collect(2);
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_EQ(sent[1].episode.o, collected[1].episode.o);
  EXPECT_EQ(sent[1].episode.u, collected[1].episode.u);
}

// Async: an episode per turn unless paused (random actions before any weights); an eval when a
// round's first version is seen, not for a round a (re)started actor joined halfway.
TEST(ActorLoopTest, AsyncEvaluatesEachNewRoundOnceAndPausesWhenAsked) {
  const config::RunConfig c = reach("async");
  ActorLoop loop(c, node_schedule(c), 3, 7);
  Recorded out;
  EXPECT_TRUE(loop.step(nullptr, false, out.sinks()));
  EXPECT_FALSE(loop.step(weights(c, 4), true, out.sinks())) << "paused";
  EXPECT_TRUE(loop.step(weights(c, 5), false, out.sinks()));
  EXPECT_TRUE(loop.step(weights(c, 6), false, out.sinks()));
  EXPECT_TRUE(loop.step(weights(c, 6), false, out.sinks()));
  EXPECT_EQ(out.events, (std::vector<std::string>{"e0", "e5", "t6", "e6", "e6"}))
      << "round 1 (versions 3-5) was joined at 4: not evaluated; round 2 at its first version, once";
  EXPECT_EQ(loop.version(), 6u);
}

}  // namespace
}  // namespace tdaher::experiment
