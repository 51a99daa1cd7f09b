// Per vendor: a writer and a reader in one process (two participants on one domain) exchange
// every message type with equal contents, 1 MiB weights, transient-local weights for a late
// joiner, and a burst of episodes through a listener without loss.
#include <algorithm>
#include <condition_variable>
#include <iostream>
#include <mutex>

#include "dds_test_util.h"

namespace tdaher::dds::test {
namespace {

class DdsVendor : public ::testing::TestWithParam<Vendor> {
 protected:
  // Each test owns two domain ids, base (Fast DDS) and base + 1 (Cyclone DDS).
  int domain(int base) const { return base + (GetParam() == Vendor::kFastDds ? 0 : 1); }
  std::string run() const {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    return unique_run(name);
  }
  ParticipantOptions opts(int base) {
    domain_ = domain(base);
    return options(GetParam(), domain_, run());
  }
  void TearDown() override { remove_leftover_shm(domain_); }
  int domain_ = -1;
};

template <class T> void expect_matched(const Writer<T>& w, const Reader<T>& r, int domain) {
  ASSERT_TRUE(w.wait_for_matched(1, kMatchTimeout))
      << "writer on '" << w.topic() << "' (domain " << domain << ") matched no reader within 8 s";
  ASSERT_TRUE(r.wait_for_matched(1, kMatchTimeout))
      << "reader on '" << r.topic() << "' (domain " << domain << ") matched no writer within 8 s";
}

TEST_P(DdsVendor, EpisodeRoundTrip) {
  const ParticipantOptions o = opts(40);
  Participant pub(o), sub(o);
  auto w = pub.writer<Episode>();
  auto r = sub.reader<Episode>();
  EXPECT_EQ(w.topic(), topic_prefix(o.run) + "/episodes");  // the run name has a '-': "/h"
  expect_matched(w, r, o.domain_id);

  const Episode sent = make_episode(o.run, 7);
  ASSERT_TRUE(w.write(sent));
  Episode got;
  ASSERT_TRUE(r.take(got, kTakeTimeout)) << "no episode within 5 s on " << r.topic();
  EXPECT_EQ(got, sent);
  EXPECT_FALSE(r.take(got, 0ms)) << "one write, two samples";
}

TEST_P(DdsVendor, OneMegabyteWeights) {
  const ParticipantOptions o = opts(42);
  Participant pub(o), sub(o);
  auto w = pub.writer<PolicyWeights>();
  auto r = sub.reader<PolicyWeights>();
  expect_matched(w, r, o.domain_id);

  // Several rounds, each taken before the next write (keep-last 1 would otherwise overwrite).
  std::vector<double> ms;
  PolicyWeights got;
  for (std::uint32_t v = 1; v <= 5; ++v) {
    const PolicyWeights sent = make_weights(o.run, v, kMegabyteFloats);
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(w.write(sent)) << "write of 1 MiB weights v" << v;
    ASSERT_TRUE(r.take(got, kTakeTimeout)) << "1 MiB weights v" << v << " not received within 5 s";
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ASSERT_EQ(got, sent) << "weights v" << v << " arrived with different contents";
  }
  std::sort(ms.begin(), ms.end());
  std::cout << vendor_name(GetParam()) << ": 1 MiB weights write->take, in process, median " << ms[ms.size() / 2]
            << " ms (min " << ms.front() << ", max " << ms.back() << ")\n";
  RecordProperty("median_ms_1MiB", std::to_string(ms[ms.size() / 2]));
}

TEST_P(DdsVendor, LateJoinerGetsLatestWeights) {
  const ParticipantOptions o = opts(44);
  Participant pub(o);
  auto w = pub.writer<PolicyWeights>();
  for (std::uint32_t v = 1; v <= 3; ++v) ASSERT_TRUE(w.write(make_weights(o.run, v, kMegabyteFloats)));

  Participant sub(o);  // joins after all three writes
  auto r = sub.reader<PolicyWeights>();
  expect_matched(w, r, o.domain_id);
  PolicyWeights got;
  ASSERT_TRUE(r.take(got, kTakeTimeout)) << "late-joining reader got no weights (transient-local)";
  EXPECT_EQ(got, make_weights(o.run, 3, kMegabyteFloats)) << "expected v3, got v" << got.version;
  EXPECT_FALSE(r.take(got, 300ms)) << "keep-last 1 must hand over only the newest, got v" << got.version;
}

template <class T> void round_trip(Participant& pub, Participant& sub, const T& sent, bool best_effort = false) {
  auto w = pub.writer<T>();
  auto r = sub.reader<T>();
  expect_matched(w, r, pub.domain_id());
  T got;
  // Best effort may drop the first sample sent right after matching: resend a few times.
  for (int attempt = 0; attempt < (best_effort ? 10 : 1); ++attempt) {
    ASSERT_TRUE(w.write(sent)) << "write on " << w.topic();
    if (r.take(got, best_effort ? 500ms : kTakeTimeout)) {
      EXPECT_EQ(got, sent) << "different contents on " << r.topic();
      return;
    }
  }
  FAIL() << "nothing received on " << r.topic();
}

TEST_P(DdsVendor, EveryMessageTypeRoundTrips) {
  const ParticipantOptions o = opts(46);
  Participant pub(o), sub(o);

  Episode empty;  // empty strings and sequences must survive too
  round_trip(pub, sub, empty);
  round_trip(pub, sub, BatchRequest{o.run, 0xfedcba9876543210ull, 8});
  Batch b{o.run,
          2,
          BatchKind::kTraining,
          4,
          25,
          3,
          4,
          ramp(100, 1),
          ramp(12, 2),
          ramp(16, 3),
          ramp(100, 4),
          {-1, 0, -1, 0},
          0.75f,
          0,
          0,
          2,
          1,
          0};
  round_trip(pub, sub, b);
  Batch n{o.run,
          3,
          BatchKind::kNormalizer,
          4,
          25,
          3,
          4,
          ramp(100, 5),
          ramp(12, 6),
          ramp(16, 7),
          ramp(100, 8),
          {0, 0, -1, 0},
          1.0f,
          2,
          1,
          0,
          0,
          0};
  round_trip(pub, sub, n);
  NodeStatus s{
      o.run, 4, "replay", "host-a", 4242, NodeState::kThrottling, 12.5, 625.0, 40.25, 1000000,         0.5f, 31,
      2,     7, 1,        2,        4,    1700000000123456789ull, 4,    2,     3,     123456789012ull, 17};
  round_trip(pub, sub, s, /*best_effort=*/true);
  round_trip(pub, sub, EvalResult{o.run, 5, 5, 31, 10, 0.7f, -15.5f});
  round_trip(pub, sub, FlowControl{o.run, 6, false, 1234567, 7654321});
}

TEST_P(DdsVendor, ListenerReceivesBurstWithoutLoss) {
  // Declared before the reader, so they outlive any callback even when an assertion returns early.
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::uint64_t> seqs;
  Episode last;

  const ParticipantOptions o = opts(48);
  Participant pub(o), sub(o);
  auto w = pub.writer<Episode>();
  auto r = sub.reader<Episode>();
  r.on_data_available([&] {
    Episode e;
    while (r.take(e, 0ms)) {
      std::lock_guard lock(mu);
      seqs.push_back(e.episode_seq);
      last = e;
      cv.notify_all();
    }
  });
  expect_matched(w, r, o.domain_id);

  constexpr std::uint64_t kCount = 500;  // below the episode history limit (1024): no blocking
  for (std::uint64_t i = 0; i < kCount; ++i) ASSERT_TRUE(w.write(make_episode(o.run, i))) << "write " << i;
  std::unique_lock lock(mu);
  const bool all = cv.wait_for(lock, 10s, [&] { return seqs.size() >= kCount; });
  ASSERT_TRUE(all) << "received " << seqs.size() << " of " << kCount << " episodes within 10 s";
  for (std::uint64_t i = 0; i < kCount; ++i) ASSERT_EQ(seqs[i], i) << "out of order or lost at " << i;
  EXPECT_EQ(last, make_episode(o.run, kCount - 1));
  lock.unlock();
  r.on_data_available(nullptr);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DdsVendor, ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                         [](const ::testing::TestParamInfo<Vendor>& p) { return std::string(vendor_name(p.param)); });

}  // namespace
}  // namespace tdaher::dds::test
