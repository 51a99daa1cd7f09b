// The sender binding rule without DDS: writers are numbers, liveliness a set, time passed in.
#include "tdaher/nodes/sender_binding.h"

#include <gtest/gtest.h>

#include <atomic>
#include <set>

namespace {

using tdaher::nodes::SenderBinding;
using tdaher::nodes::SenderBindings;
using Verdict = SenderBinding::Verdict;
using namespace std::chrono_literals;

struct Writers {
  std::set<tdaher::dds::WriterId> alive;
  SenderBinding::Alive fn() {
    return [this](tdaher::dds::WriterId w) { return alive.count(w) > 0; };
  }
};

const SenderBinding::Clock::time_point t0 = SenderBinding::Clock::now();

TEST(SenderBinding, TheFirstWriterIsBoundAndAnotherIsRefusedWhileItLives) {
  Writers w;
  w.alive = {1, 2};
  SenderBinding b("replay", w.fn(), 2s);
  EXPECT_EQ(b.judge(1, t0), Verdict::kBound);
  EXPECT_EQ(b.judge(2, t0 + 1s), Verdict::kOther);
  EXPECT_EQ(b.judge(1, t0 + 2s), Verdict::kBound);
  EXPECT_EQ(b.judge(2, t0 + 60s), Verdict::kOther);
  ASSERT_TRUE(b.bound().has_value());
  EXPECT_EQ(*b.bound(), 1u);
  EXPECT_EQ(b.why(), "from a writer other than the replay's");
}

TEST(SenderBinding, ARestartedNodesNewWriterSucceedsTheOneThatIsGone) {
  Writers w;
  w.alive = {1};
  SenderBinding b("learner", w.fn(), 2s);
  EXPECT_EQ(b.judge(1, t0), Verdict::kBound);
  EXPECT_TRUE(b.bound_alive(t0 + 10s));  // its last sign of life
  // It crashes at t0 + 10 s; its successor writes at once, while its lease has not lapsed yet.
  w.alive = {1, 3};
  EXPECT_EQ(b.judge(3, t0 + 11s), Verdict::kOther);
  w.alive = {3};  // the lease lapsed
  EXPECT_EQ(b.judge(3, t0 + 12s), Verdict::kSuccessor);
  EXPECT_EQ(*b.bound(), 3u);
  EXPECT_EQ(b.judge(3, t0 + 13s), Verdict::kBound);
  EXPECT_EQ(b.judge(1, t0 + 14s), Verdict::kOther);  // the old one, should it come back
}

TEST(SenderBinding, AWriterThatWroteAllAlongNeverSucceeds) {
  Writers w;
  w.alive = {1, 9};
  SenderBinding b("replay", w.fn(), 2s);
  EXPECT_EQ(b.judge(1, t0), Verdict::kBound);
  EXPECT_EQ(b.judge(9, t0 + 1s), Verdict::kOther);  // an outsider with the run id
  EXPECT_TRUE(b.bound_alive(t0 + 30s));
  w.alive = {9};  // the bound writer's lease lapses (a loaded host, or a crash)
  EXPECT_FALSE(b.bound_alive(t0 + 32s));
  EXPECT_EQ(b.judge(9, t0 + 33s), Verdict::kOther);
  EXPECT_FALSE(b.may_succeed(9, t0 + 40s));
  // Twenty new writers later it still counts as first seen at t0 + 1 s.
  for (tdaher::dds::WriterId x = 100; x < 120; ++x) b.first_seen(x, t0 + 50s);
  EXPECT_EQ(b.first_seen(9, t0 + 60s), t0 + 1s);
  EXPECT_EQ(b.judge(9, t0 + 61s), Verdict::kOther);
  // A restarted node's writer (first seen after the bound one's last sign of life) does.
  w.alive = {9, 5};
  EXPECT_EQ(b.judge(5, t0 + 62s), Verdict::kSuccessor);
}

TEST(SenderBinding, AWriterThatIsNotAliveDoesNotSucceed) {
  Writers w;
  w.alive = {1};
  SenderBinding b("replay", w.fn(), 2s);
  EXPECT_EQ(b.judge(1, t0), Verdict::kBound);
  w.alive = {};
  EXPECT_EQ(b.judge(4, t0 + 1s), Verdict::kOther);  // gone already (e.g. a write from a process that ended)
  EXPECT_EQ(*b.bound(), 1u);
}

TEST(SenderBinding, AdmitCountsWhatItRefuses) {
  Writers w;
  w.alive = {1, 2};
  SenderBinding b("replay", w.fn(), 2s);
  std::atomic<std::int64_t> refused{0};
  EXPECT_TRUE(b.admit(1, refused, "test", "a batch", false));
  EXPECT_FALSE(b.admit(2, refused, "test", "a batch", false));
  EXPECT_FALSE(b.admit(2, refused, "test", "a batch", false));
  EXPECT_TRUE(b.admit(1, refused, "test", "a batch", false));
  EXPECT_EQ(refused.load(), 2);
}

TEST(SenderBindings, EachKeyHasItsOwnSender) {
  Writers w;
  w.alive = {1, 2};
  SenderBindings evals("actor", w.fn());
  EXPECT_EQ(evals[0].judge(1, t0), Verdict::kBound);
  EXPECT_EQ(evals[1].judge(2, t0), Verdict::kBound);
  EXPECT_EQ(evals[0].judge(2, t0 + 1s), Verdict::kOther);  // actor 1's writer cannot speak for actor 0
  EXPECT_EQ(evals[0].why(), "from a writer other than the actor 0's");
}

}  // namespace
