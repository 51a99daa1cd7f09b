// The replay node validates every Episode it receives over DDS: wrong dims, a NaN, a foreign run
// name, a wrong step count or a truncated array is dropped and counted, and the node keeps
// storing good episodes and serving batches against credits. Domain 100.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/replay_node.h"
#include "tdaher/nodes/run_id.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using test::eventually;
constexpr int kDomain = 100;

dds::Episode good_episode(const std::string& run, std::uint64_t seq) {
  dds::Episode e;
  e.run = run;
  e.actor_id = 1;
  e.episode_seq = seq;
  e.obs_dim = 10;
  e.goal_dim = 3;
  e.action_dim = 4;
  e.steps = 50;
  e.o.assign(51 * 10, 0.5f);
  e.ag.resize(51 * 3);
  for (std::size_t i = 0; i < e.ag.size(); ++i) e.ag[i] = 1.0f + 0.001f * static_cast<float>(i);
  e.g.assign(50 * 3, 1.1f);
  e.u.assign(50 * 4, 0.25f);
  e.run_id = default_run_id(run);
  // the return its goals give: -1 per step whose next achieved goal is 5 cm or more from g
  for (std::size_t t = 0; t < 50; ++t) {
    double d2 = 0;
    for (std::size_t k = 0; k < 3; ++k) d2 += std::pow(static_cast<double>(e.ag[(t + 1) * 3 + k]) - e.g[t * 3 + k], 2);
    e.episode_return -= std::sqrt(d2) > 0.05 ? 1.0f : 0.0f;
  }
  return e;
}

// A replay node of a FetchReach run (batch 32, domain 100) on a thread of its own; stopped, and the
// domain's shared memory of a crashed earlier run removed, at the end of the scope.
struct RunningReplay {
  explicit RunningReplay(const std::string& name) : run(dds::test::unique_run(name)) {
    o.config = config::from_overrides({"task=FetchReach", "train.batch_size=32", "dds.domain_id=100"});
    o.run = run;
    o.stop = &stop;
    o.verbose = false;
    node.emplace(o);
    thread = std::thread([this] { node->run(); });
  }
  ~RunningReplay() {
    stop = true;
    thread.join();
    dds::test::remove_leftover_shm(kDomain);
  }
  const ReplayCounters& counters() const { return node->counters(); }

  const std::string run;
  NodeOptions o;
  std::atomic<bool> stop{false};
  std::optional<ReplayNode> node;
  std::thread thread;
};

TEST(ReplayNodeTest, DropsAndCountsMalformedEpisodesAndKeepsServing) {
  RunningReplay node("replay_node");
  const std::string& run = node.run;
  const NodeOptions& o = node.o;

  {
    dds::Participant p(participant_options(o.config, run));
    auto episodes = p.writer<dds::Episode>();
    auto requests = p.writer<dds::BatchRequest>();
    auto batches = p.reader<dds::Batch>();
    ASSERT_TRUE(episodes.wait_for_matched(1, dds::test::kMatchTimeout));
    ASSERT_TRUE(requests.wait_for_matched(1, dds::test::kMatchTimeout));
    ASSERT_TRUE(batches.wait_for_matched(1, dds::test::kMatchTimeout));

    std::vector<dds::Episode> bad;
    bad.push_back(good_episode(run, 100));
    bad.back().obs_dim = 25;  // a FetchPush episode on a FetchReach run
    bad.back().o.assign(51 * 25, 0.0f);
    bad.push_back(good_episode(run, 101));
    bad.back().o[17] = std::nanf("");
    bad.push_back(good_episode("someone_else", 102));
    bad.push_back(good_episode(run, 103));
    bad.back().steps = 49;
    bad.push_back(good_episode(run, 104));
    bad.back().u.pop_back();
    bad.push_back(good_episode(run, 105));
    bad.back().g[3] = std::numeric_limits<float>::infinity();
    bad.push_back(good_episode(run, 106));
    bad.back().o[5] = 1e18f;  // finite, and beyond anything the Fetch world holds
    bad.push_back(good_episode(run, 107));
    bad.back().episode_return = 0.0f;  // its goals say otherwise
    bad.push_back(good_episode(run, 108));
    bad.back().run_id ^= 1;  // another run instance of the same name
    const int foreign = 2;   // "someone_else" and 108
    int good = 0;
    for (std::uint64_t i = 0; i < 3; ++i, ++good) ASSERT_TRUE(episodes.write(good_episode(run, i)));
    for (const auto& e : bad) ASSERT_TRUE(episodes.write(e));
    for (std::uint64_t i = 3; i < 5; ++i, ++good) ASSERT_TRUE(episodes.write(good_episode(run, i)));
    ASSERT_TRUE(episodes.wait_for_acks(5s));

    ASSERT_TRUE(
        eventually([&] { return node.counters().received.load() == good + static_cast<int>(bad.size()); }, 10s));
    EXPECT_EQ(node.counters().drops.total(), static_cast<std::int64_t>(bad.size()));
    EXPECT_EQ(node.counters().drops.foreign.load(), foreign);
    EXPECT_EQ(node.counters().drops.invalid.load(), static_cast<std::int64_t>(bad.size()) - foreign);
    // (inserted is counted at the end of the replay's loop turn, received as each one comes)
    EXPECT_TRUE(eventually([&] { return node.counters().inserted.load() == good; }, 10s))
        << node.counters().inserted.load();

    // Batches only against credits: none has been served yet.
    EXPECT_EQ(node.counters().batches.load(), 0);
    // More credits than dds.credits (4) allow: refused.
    ASSERT_TRUE(requests.write(dds::BatchRequest{run, default_run_id(run), 1000}));
    ASSERT_TRUE(eventually([&] { return node.counters().drops.unexpected.load() == 1; }, 10s));
    ASSERT_TRUE(requests.write(dds::BatchRequest{run, default_run_id(run), 3}));
    int training = 0, normaliser_steps = 0;
    dds::Batch b;
    const auto end = std::chrono::steady_clock::now() + 10s;
    while (training < 3 && std::chrono::steady_clock::now() < end) {
      if (!batches.take(b, 100ms)) continue;
      ASSERT_EQ(b.run, run);
      if (b.kind == dds::BatchKind::kNormalizer) {
        EXPECT_EQ(b.size, b.episodes * 50u);
        normaliser_steps += static_cast<int>(b.size);
        continue;
      }
      ASSERT_EQ(b.kind, dds::BatchKind::kTraining);
      EXPECT_EQ(b.episodes, 0u);
      ++training;
      EXPECT_EQ(b.size, 32u);
      EXPECT_EQ(b.o.size(), 32u * 10);
      EXPECT_EQ(b.r.size(), 32u);
      for (float x : b.o) ASSERT_TRUE(std::isfinite(x));
    }
    EXPECT_EQ(training, 3);
    EXPECT_EQ(normaliser_steps, good * 50);  // the HER input of every stored episode, once
    EXPECT_FALSE(batches.take(b, 300ms)) << "a batch beyond the credits";
  }
}

// An episode its writer sent before (a vendor re-delivering a reliable stream) is dropped and
// counted, never stored twice; a restarted actor (a new writer, the same actor id) counts from 0
// again and is stored.
TEST(ReplayNodeTest, DropsAnEpisodeDeliveredAgainAndTakesARestartedActorsNewSequence) {
  RunningReplay node("replay_repeat");
  const std::string& run = node.run;
  const auto send = [&](std::vector<std::uint64_t> seqs) {
    dds::Participant p(participant_options(node.o.config, run));  // one actor process: one writer
    auto episodes = p.writer<dds::Episode>();
    ASSERT_TRUE(episodes.wait_for_matched(1, dds::test::kMatchTimeout));
    for (const std::uint64_t seq : seqs) ASSERT_TRUE(episodes.write(good_episode(run, seq)));
    ASSERT_TRUE(episodes.wait_for_acks(5s));
  };
  send({0, 1, 2, 1, 2, 3});  // 1 and 2 again: repeats
  ASSERT_TRUE(eventually([&] { return node.counters().received.load() == 6; }, 10s));
  EXPECT_EQ(node.counters().inserted.load(), 4);
  EXPECT_EQ(node.counters().repeats.load(), 2);
  EXPECT_EQ(node.counters().drops.unexpected.load(), 2);
  send({0, 1, 3});  // the actor restarted: a new writer; 2 is lost
  ASSERT_TRUE(eventually([&] { return node.counters().received.load() == 9; }, 10s));
  EXPECT_EQ(node.counters().inserted.load(), 7);
  EXPECT_EQ(node.counters().repeats.load(), 2);
  EXPECT_EQ(node.counters().lost.load(), 1);
}

// The learner's check of every received Batch (fuzzed by fuzz/wire_fuzz.cc).
TEST(BatchFitsTest, TakesTheRunsShapesOnlyAndFiniteValues) {
  const BatchShape shape{5, 3, 4, /*batch_size=*/2, /*steps_per_episode=*/3};
  const auto batch = [](dds::BatchKind kind, std::uint32_t n) {
    dds::Batch b;
    b.kind = kind;
    b.size = n;
    b.obs_dim = 5, b.goal_dim = 3, b.action_dim = 4;
    b.o.assign(n * 5, 0.1f), b.o2 = b.o, b.g.assign(n * 3, 0.2f), b.u.assign(n * 4, 0.3f), b.r.assign(n, -1.0f);
    return b;
  };
  const dds::Batch training = batch(dds::BatchKind::kTraining, 2);
  EXPECT_TRUE(batch_fits(training, shape));
  dds::Batch normalizer = batch(dds::BatchKind::kNormalizer, 6);
  normalizer.episodes = 2, normalizer.successes = 1;
  EXPECT_TRUE(batch_fits(normalizer, shape));

  const auto refused = [&](const char* why, auto change, dds::Batch b) {
    change(b);
    EXPECT_FALSE(batch_fits(b, shape)) << why;
  };
  refused(
      "a training batch of another size", [](dds::Batch&) {}, batch(dds::BatchKind::kTraining, 3));
  refused(
      "a normaliser batch of part of an episode", [](dds::Batch& b) { b.episodes = 1; }, normalizer);
  refused(
      "more successes than episodes", [](dds::Batch& b) { b.successes = 3; }, normalizer);
  refused(
      "episodes in a training batch (they would count as env steps)", [](dds::Batch& b) { b.episodes = 1; }, training);
  refused(
      "a kind outside the IDL's", [](dds::Batch& b) { b.kind = static_cast<dds::BatchKind>(7); }, training);
  refused(
      "another goal dim", [](dds::Batch& b) { b.goal_dim = 2; }, training);
  refused(
      "more augmented rows than rows", [](dds::Batch& b) { b.augmented = 3; }, training);
  refused(
      "a short o2", [](dds::Batch& b) { b.o2.pop_back(); }, training);
  refused(
      "a NaN reward", [](dds::Batch& b) { b.r[1] = std::nanf(""); }, training);
  refused(
      "an infinite observation", [](dds::Batch& b) { b.o[0] = INFINITY; }, training);
  refused(
      "a NaN epsilon", [](dds::Batch& b) { b.epsilon = std::nanf(""); }, training);
  refused(
      "an empty batch", [](dds::Batch& b) { b = dds::Batch{}; }, training);
}

}  // namespace
}  // namespace tdaher::nodes
