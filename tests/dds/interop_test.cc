// Fast DDS <-> Cyclone DDS in one process: the two stacks share nothing (no shared memory across
// vendors), so every sample crosses UDP on 127.0.0.1 and exercises discovery by unicast peers.
#include <iostream>

#include "dds_test_util.h"

namespace tdaher::dds::test {
namespace {

void exchange(Vendor from, Vendor to, int domain, const std::vector<std::string>& peers) {
  const std::string run = unique_run(std::string("interop_") + vendor_name(from) + "_to_" + vendor_name(to));
  ParticipantOptions wo = options(from, domain, run), ro = options(to, domain, run);
  wo.peers = ro.peers = peers;
  Participant pub(wo), sub(ro);
  auto w = pub.writer<Episode>();
  auto r = sub.reader<Episode>();
  auto ww = pub.writer<PolicyWeights>();
  auto wr = sub.reader<PolicyWeights>();
  // The reader side must have matched too: across vendors a "matched" writer does not mean the
  // reader knows it yet, and volatile samples sent before that are lost (seen with Fast DDS 2.9 and
  // Cyclone DDS 0.10).
  for (const auto* what : {"episodes", "weights"}) {
    const bool episodes = std::string(what) == "episodes";
    ASSERT_TRUE(episodes ? w.wait_for_matched(1, kMatchTimeout) : ww.wait_for_matched(1, kMatchTimeout))
        << vendor_name(from) << " writer of " << what << " matched no " << vendor_name(to) << " reader on domain "
        << domain << " within 8 s";
    ASSERT_TRUE(episodes ? r.wait_for_matched(1, kMatchTimeout) : wr.wait_for_matched(1, kMatchTimeout))
        << vendor_name(to) << " reader of " << what << " matched no " << vendor_name(from) << " writer on domain "
        << domain << " within 8 s";
  }

  const Episode sent = make_episode(run, 11);
  ASSERT_TRUE(w.write(sent));
  Episode got;
  ASSERT_TRUE(r.take(got, kTakeTimeout)) << vendor_name(to) << " got no episode from " << vendor_name(from);
  EXPECT_EQ(got, sent);

  const PolicyWeights weights = make_weights(run, 9, kMegabyteFloats);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(ww.write(weights));
  PolicyWeights wgot;
  ASSERT_TRUE(wr.take(wgot, kTakeTimeout)) << vendor_name(to) << " got no 1 MiB weights from " << vendor_name(from);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(wgot, weights);
  std::cout << vendor_name(from) << " -> " << vendor_name(to) << ": 1 MiB weights write->take " << ms << " ms\n";
}

TEST(DdsInterop, CycloneWriterToFastReader) {
  exchange(Vendor::kCycloneDds, Vendor::kFastDds, 50, {});
  remove_leftover_shm(50);
}

// Also passes the peers option on both sides (it must merge with the profile's peer list).
TEST(DdsInterop, FastWriterToCycloneReader) {
  exchange(Vendor::kFastDds, Vendor::kCycloneDds, 51, {"127.0.0.1"});
  remove_leftover_shm(51);
}

}  // namespace
}  // namespace tdaher::dds::test
