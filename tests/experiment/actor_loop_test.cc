#include "tdaher/experiment/actor_loop.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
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
            },
            {}};
  }
};

config::RunConfig reach(const std::string& schedule) {
  return config::from_overrides({"task=FetchReach", "ddpg.hidden=16", "train.n_actors=2", "train.rollouts_per_actor=2",
                                 "train.cycles_per_epoch=3", "train.n_test_rollouts=2", "dds.schedule=" + schedule});
}

std::shared_ptr<const PolicyWeights> weights(const config::RunConfig& c, std::uint32_t version) {
  return std::make_shared<const PolicyWeights>(
      PolicyWeights{version, learner::Ddpg(ddpg_config(c)).policy_parameters()});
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
  const ActorSinks sinks{
      [&](int, std::uint64_t, std::uint32_t, actor::EpisodeResult e) { sent.push_back(std::move(e)); },
      [](const EvalReport&) {},
      {}};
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
  ActorLoop loop(c, node_schedule(c), 1, 7);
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

// Async: a round is the config's n_actors x n_test_rollouts episodes however many actors run, so
// an actor whose id is n_actors or more explores and never evaluates (nor hands a round on).
TEST(ActorLoopTest, AsyncActorsBeyondTheConfigsWorkersRunNoTestRounds) {
  const config::RunConfig c = reach("async");  // train.n_actors 2
  ActorLoop first(c, node_schedule(c), 1, 7), beyond(c, node_schedule(c), 2, 7);
  EXPECT_TRUE(first.evaluates_rounds());
  EXPECT_FALSE(beyond.evaluates_rounds());
  Recorded out;
  ActorSinks sinks = out.sinks();
  sinks.round = [&](std::shared_ptr<const PolicyWeights> w) { out.events.push_back(event('r', w->version)); };
  for (std::uint32_t v : {0u, 3u, 6u}) EXPECT_TRUE(beyond.step(weights(c, v), false, out.sinks()));
  EXPECT_TRUE(beyond.step(weights(c, 9), false, sinks));
  EXPECT_EQ(out.events, (std::vector<std::string>{"e0", "e3", "e6", "e9"})) << "episodes only";
}

// Async with a round sink: the round's first version goes there (the weights themselves), and
// step() runs no test episode of its own.
TEST(ActorLoopTest, AsyncHandsEachNewRoundToTheRoundSink) {
  const config::RunConfig c = reach("async");
  ActorLoop loop(c, node_schedule(c), 0, 7);
  Recorded out;
  ActorSinks sinks = out.sinks();
  std::vector<std::shared_ptr<const PolicyWeights>> rounds;
  sinks.round = [&](std::shared_ptr<const PolicyWeights> w) {
    out.events.push_back(event('r', w->version));
    rounds.push_back(std::move(w));
  };
  const auto v3 = weights(c, 3), v6 = weights(c, 6);
  EXPECT_TRUE(loop.step(v3, false, sinks));
  EXPECT_TRUE(loop.step(weights(c, 4), false, sinks));
  EXPECT_FALSE(loop.step(v6, true, sinks)) << "paused, but the round is handed on";
  EXPECT_EQ(out.events, (std::vector<std::string>{"r3", "e3", "e4", "r6"}));
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(rounds[0], v3) << "the weights object itself, not a copy";
  EXPECT_EQ(rounds[1], v6);
}

// Collects a BackgroundEvaluator's reports, with the nice value of the thread that sent each.
struct Reports {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<EvalReport> reports;
  std::vector<int> nice;
  void add(const EvalReport& r) {
    const int n = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()));
    const std::lock_guard<std::mutex> lock(mu);
    reports.push_back(r);
    nice.push_back(n);
    cv.notify_all();
  }
  bool wait_for(std::size_t n) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(60), [&] { return reports.size() >= n; });
  }
};

// Rounds in the order submitted, each with its own weights and n_test_rollouts episodes, on a
// nice-19 thread; the same episodes as an ActorLoop of the same seed evaluating inline.
TEST(BackgroundEvaluatorTest, EvaluatesRoundsInOrderOnANiceThreadAsAnInlineLoopWould) {
  const config::RunConfig c = reach("async");
  Reports out;
  ActorLoop inline_loop(c, node_schedule(c), 5, 11);
  inline_loop.set_policy(*weights(c, 3));
  const EvalReport expected3 = inline_loop.evaluate(c.train.n_test_rollouts);
  inline_loop.set_policy(*weights(c, 6));
  const EvalReport expected6 = inline_loop.evaluate(c.train.n_test_rollouts);
  {
    BackgroundEvaluator evaluator(c, node_schedule(c), 5, 11, [&](const EvalReport& r) { out.add(r); }, {});
    evaluator.submit(weights(c, 3));
    evaluator.submit(weights(c, 6));
    EXPECT_GE(evaluator.pending(), 1);
    ASSERT_TRUE(out.wait_for(2)) << "two rounds within 60 s";
    for (int i = 0; i < 100 && evaluator.pending() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_EQ(evaluator.pending(), 0);
  }
  ASSERT_EQ(out.reports.size(), 2u);
  const EvalReport* expected[] = {&expected3, &expected6};
  for (std::size_t i = 0; i < 2; ++i) {
    const EvalReport& r = out.reports[i];
    EXPECT_EQ(r.actor_id, 5);
    EXPECT_EQ(r.policy_version, expected[i]->policy_version);
    EXPECT_EQ(r.episodes, c.train.n_test_rollouts);
    EXPECT_EQ(r.successes, expected[i]->successes);
    EXPECT_EQ(r.returns, expected[i]->returns);
    EXPECT_EQ(out.nice[i], 19) << "the test episodes run at the lowest priority";
  }
}

// A stop ends a running round and the thread: the destructor does not wait for queued rounds.
TEST(BackgroundEvaluatorTest, StopEndsItWithoutRunningTheQueue) {
  config::RunConfig c = reach("async");
  c.train.n_test_rollouts = 1000;  // minutes of episodes if it ran them
  Reports out;
  std::atomic<bool> stop{false};
  const auto start = std::chrono::steady_clock::now();
  {
    BackgroundEvaluator evaluator(
        c, node_schedule(c), 0, 1, [&](const EvalReport& r) { out.add(r); }, [&] { return stop.load(); });
    for (std::uint32_t v = 3; v <= 30; v += 3) evaluator.submit(weights(c, v));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_EQ(evaluator.pending(), 10);
    stop = true;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_LE(out.reports.size(), 1u) << "at most the round that was running, cut short";
  if (!out.reports.empty()) {
    EXPECT_LT(out.reports[0].episodes, 1000);
  }
}

}  // namespace
}  // namespace tdaher::experiment
