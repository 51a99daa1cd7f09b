// Two processes: in one process Fast DDS delivers intra-process, bypassing its transports, so
// here the reader is a child (this same test binary, running the disabled DdsChild test). 1 MiB
// weights go out, the child checks the contents and answers with a small BatchRequest "pong".
// Covers Fast DDS shared memory, Cyclone UDP on loopback, both interop directions, and the peers
// option (with a profile whose only peer is a dead port, discovery must come from the option), and
// Fast DDS data-sharing (both sides know the weights' size): the child then maps the writer's pool.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "dds_test_util.h"

extern char** environ;

namespace tdaher::dds::test {
namespace {

constexpr int kRounds = 20;  // the first few large samples are slow (warm-up), so take a median of many
constexpr const char* kChildEnv = "TDAHER_DDS_CHILD";  // "<vendor> <domain> <run> <profile|-> <shared|->"

// With a profile, the participant also gets the option peers = {127.0.0.1}; shared: it knows the
// weights' size (ParticipantOptions::policy_weights_floats), as the nodes of a run do.
ParticipantOptions child_options(Vendor vendor, int domain, const std::string& run, const std::string& profile,
                                 bool shared) {
  ParticipantOptions o = options(vendor, domain, run);
  if (profile != "-") {
    o.profile = profile;
    o.peers = {"127.0.0.1"};
  }
  if (shared) o.policy_weights_floats = static_cast<std::uint32_t>(kMegabyteFloats);
  return o;
}

// What a parent puts in kChildEnv, and what a child makes of it (nullopt: not a child).
std::string child_spec(Vendor vendor, int domain, const std::string& run, const std::string& profile, bool shared) {
  return std::string(vendor_name(vendor)) + " " + std::to_string(domain) + " " + run + " " + profile +
         (shared ? " shared" : " -");
}
std::optional<ParticipantOptions> options_from_child_env(std::string& run) {
  const char* spec = std::getenv(kChildEnv);
  if (spec == nullptr) return std::nullopt;
  std::istringstream in(spec);
  std::string vendor, profile, shared;
  int domain = -1;
  in >> vendor >> domain >> run >> profile >> shared;
  return child_options(parse_vendor(vendor), domain, run, profile, shared == "shared");
}

// The default profile with its discovery peer replaced by one where nobody listens.
std::string write_peerless_profile(Vendor vendor, const std::string& run) {
  std::ifstream in(profile_path(options(vendor, 0, "x")));
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const bool fast = vendor == Vendor::kFastDds;
  const std::string open = fast ? "<initialPeersList>" : "<Peers>", close = fast ? "</initialPeersList>" : "</Peers>";
  // Port 7399 is below every domain's port range, so nobody answers there.
  const std::string unreachable =
      fast ? "<locator><udpv4><address>127.0.0.1</address><port>7399</port></udpv4></locator>"
           : "<Peer address=\"127.0.0.1:7399\"/>";
  const auto a = xml.find(open), b = xml.find(close);
  if (a == std::string::npos || b == std::string::npos) return "";
  xml = xml.substr(0, a + open.size()) + unreachable + xml.substr(b);
  const std::string path =
      (std::filesystem::temp_directory_path() / (run + "_" + vendor_name(vendor) + ".xml")).string();
  std::ofstream(path) << xml;
  return path;
}

// The child: echoes each weights version back (in credits), with run_id 1 when the contents matched.
TEST(DdsChild, DISABLED_EchoWeights) {
  std::string run;
  const auto o = options_from_child_env(run);
  if (!o) GTEST_SKIP() << "only runs as the child of DdsProcess";
  Participant p(*o);
  auto weights = p.reader<PolicyWeights>();
  auto pong = p.writer<BatchRequest>();
  // A volatile sample written before the writer matches is lost: wait, as every node must.
  ASSERT_TRUE(pong.wait_for_matched(1, kMatchTimeout)) << "child: pong writer matched no reader";
  PolicyWeights got;
  for (int i = 0; i < kRounds; ++i) {
    ASSERT_TRUE(weights.take(got, 15s)) << "child: no weights in round " << i;
    const bool same = got == make_weights(run, got.version, kMegabyteFloats);
    ASSERT_TRUE(pong.write(BatchRequest{run, same ? 1u : 0u, got.version}));  // run_id: same?; credits: the version
  }
  ASSERT_TRUE(pong.wait_for_acks(5s)) << "child: last pong not acknowledged";
}

struct Pair {
  Vendor writer, reader;
  int domain;
  bool peers_option = false;  // discovery only through ParticipantOptions::peers
  bool shared = false;        // both know the weights' size: Fast DDS to Fast DDS by data-sharing
};

class DdsProcess : public ::testing::TestWithParam<Pair> {
 protected:
  void TearDown() override { remove_leftover_shm(GetParam().domain); }
};

// Spawns the child (this binary running the disabled test `child_test`); returns its pid.
pid_t spawn_child(const std::string& spec, const std::string& child_test = "DdsChild.DISABLED_EchoWeights") {
  const std::string env_entry = std::string(kChildEnv) + "=" + spec;
  std::vector<char*> env;
  for (char** e = environ; *e != nullptr; ++e) env.push_back(*e);
  env.push_back(const_cast<char*>(env_entry.c_str()));
  env.push_back(nullptr);
  std::string filter = "--gtest_filter=" + child_test, disabled = "--gtest_also_run_disabled_tests";
  char* argv[] = {const_cast<char*>("dds_test_child"), filter.data(), disabled.data(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv, env.data());
  if (rc != 0) return -1;
  return pid;
}

// Waits up to `timeout` for the child; kills it if it hangs. Returns its exit status, or -1.
int reap(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(20ms);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_P(DdsProcess, OneMegabyteWeightsToAnotherProcess) {
  const Pair pair = GetParam();
  const std::string run = unique_run(std::string("proc_") + vendor_name(pair.writer) + "_" + vendor_name(pair.reader) +
                                     (pair.peers_option ? "_peers" : "") + (pair.shared ? "_shared" : ""));
  std::string parent_profile = "-", child_profile = "-";
  struct RemoveFiles {
    const std::string &a, &b;
    ~RemoveFiles() {
      for (const std::string& f : {a, b}) {
        if (f != "-" && !f.empty()) std::filesystem::remove(f);
      }
    }
  } remove_profiles{parent_profile, child_profile};
  if (pair.peers_option) {
    parent_profile = write_peerless_profile(pair.writer, run + "_parent");
    child_profile = write_peerless_profile(pair.reader, run + "_child");
    ASSERT_FALSE(parent_profile.empty() || child_profile.empty()) << "no peer list found in the default profiles";
  }
  const pid_t child = spawn_child(child_spec(pair.reader, pair.domain, run, child_profile, pair.shared));
  ASSERT_GT(child, 0) << "cannot spawn the child reader";
  // Kills the child if an assertion below returns early, so no process outlives the test.
  struct Guard {
    pid_t pid;
    ~Guard() {
      if (pid > 0) reap(pid, 0ms);
    }
  } guard{child};

  std::vector<double> ms;
  {
    std::optional<Participant> created;
    try {
      created.emplace(child_options(pair.writer, pair.domain, run, parent_profile, pair.shared));
    } catch (const Error& e) {
      // Fast DDS takes one profiles file per process; ctest runs each test in its own process.
      if (std::string(e.what()).find("already uses profiles file") == std::string::npos) throw;
      GTEST_SKIP() << "needs a process of its own (run it alone or through ctest): " << e.what();
    }
    Participant& p = *created;
    auto w = p.writer<PolicyWeights>();
    auto pong = p.reader<BatchRequest>();
    ASSERT_TRUE(w.wait_for_matched(1, kMatchTimeout) && pong.wait_for_matched(1, kMatchTimeout))
        << vendor_name(pair.writer) << " parent and " << vendor_name(pair.reader)
        << " child did not match within 8 s on domain " << pair.domain;
    BatchRequest answer;
    for (std::uint32_t v = 1; v <= kRounds; ++v) {
      const PolicyWeights sent = make_weights(run, v, kMegabyteFloats);
      const auto t0 = std::chrono::steady_clock::now();
      ASSERT_TRUE(w.write(sent));
      ASSERT_TRUE(pong.take(answer, kTakeTimeout)) << "no answer from the child for weights v" << v;
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      EXPECT_EQ(answer.credits, v);
      EXPECT_EQ(answer.run_id, 1u) << "the child received weights v" << v << " with different contents";
      if (v == 1) {  // the child reads the writer's pool only by data-sharing
        const bool both_fast = pair.writer == Vendor::kFastDds && pair.reader == Vendor::kFastDds;
        EXPECT_EQ(mapped_writer_pools(child) > 0, pair.shared && both_fast)
            << "the child maps " << mapped_writer_pools(child) << " data-sharing writer pools";
      }
    }
    // Reaped while our reader lives: the child waits for its last pong to be acknowledged.
    guard.pid = -1;
    EXPECT_EQ(reap(child, 10s), 0) << "child reader failed or hung (see its output above)";
  }
  std::sort(ms.begin(), ms.end());
  std::cout << vendor_name(pair.writer) << " -> " << vendor_name(pair.reader)
            << " child: 1 MiB + pong round trip, median " << ms[ms.size() / 2] << " ms (min " << ms.front() << ", max "
            << ms.back() << ")\n";
}

INSTANTIATE_TEST_SUITE_P(Pairs, DdsProcess,
                         ::testing::Values(Pair{Vendor::kFastDds, Vendor::kFastDds, 52},
                                           Pair{Vendor::kCycloneDds, Vendor::kCycloneDds, 53},
                                           Pair{Vendor::kFastDds, Vendor::kCycloneDds, 54},
                                           Pair{Vendor::kCycloneDds, Vendor::kFastDds, 55},
                                           Pair{Vendor::kFastDds, Vendor::kFastDds, 56, true},
                                           Pair{Vendor::kCycloneDds, Vendor::kCycloneDds, 57, true},
                                           Pair{Vendor::kFastDds, Vendor::kFastDds, 148, false, true},
                                           Pair{Vendor::kFastDds, Vendor::kCycloneDds, 149, false, true},
                                           Pair{Vendor::kCycloneDds, Vendor::kFastDds, 150, false, true}),
                         [](const ::testing::TestParamInfo<Pair>& p) {
                           return std::string(vendor_name(p.param.writer)) + "_to_" + vendor_name(p.param.reader) +
                                  (p.param.peers_option ? "_via_peers_option" : "") +
                                  (p.param.shared ? "_size_known" : "");
                         });

// The child of WriterLiveliness: writes a weights version every 200 ms, as a learner publishes,
// until it is killed (its parent stops, continues and kills it). Cyclone readers count a writer
// alive again only on its next sample, Fast DDS readers on its participant's next assertion.
TEST(DdsChild, DISABLED_WeightsWriterThatStays) {
  std::string run;
  const auto o = options_from_child_env(run);
  if (!o) GTEST_SKIP() << "only runs as the child of WriterLiveliness";
  Participant p(*o);
  auto weights = p.writer<PolicyWeights>();
  for (std::uint32_t v = 1; v <= 600; ++v) {                            // 120 s: the parent kills it long before
    ASSERT_TRUE(weights.write(make_weights(run, v, kMegabyteFloats)));  // transient-local: v 1 reaches a late reader
    std::this_thread::sleep_for(200ms);
  }
}

struct LivelinessPair {
  Vendor writer, reader;
  int domain;
  bool shared = false;  // both know the weights' size, as a run's nodes do (Fast DDS: data-sharing)
};
class WriterLiveliness : public ::testing::TestWithParam<LivelinessPair> {
 protected:
  // The killed Fast DDS children leave their segments and data-sharing pools in /dev/shm, which
  // remove_leftover_shm takes only once they are 10 s old (a file that a concurrent test is
  // creating must not go): so wait for that, as no later test may come to remove them.
  void TearDown() override {
    if (GetParam().writer == Vendor::kFastDds) std::this_thread::sleep_until(last_kill_ + 11s);
    remove_leftover_shm(GetParam().domain);
  }
  std::chrono::steady_clock::time_point last_kill_ = std::chrono::steady_clock::now();
};

// Polls `alive` until it returns `want`; how long that took, or nullopt after `timeout`.
std::optional<double> seconds_until(const std::function<bool()>& alive, bool want, std::chrono::milliseconds timeout) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < timeout) {
    if (alive() == want) return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::this_thread::sleep_for(20ms);
  }
  return std::nullopt;
}

// The weights writer's 2 s liveliness lease (qos_for): a reader sees the writer of a stopped or
// killed process as not alive within seconds, while its participant is still matched (Fast DDS
// keeps a crashed participant for its 20 s lease), and another process's writer stays alive
// throughout (with Fast DDS 2.9's AUTOMATIC liveliness it kept the dead one alive too). So
// actors follow a restarted learner soon after a crash (ActorProcess::adopt_waiting_weights).
TEST_P(WriterLiveliness, AStoppedOrKilledWritersProcessIsNotAliveWithinSeconds) {
  const LivelinessPair pair = GetParam();
  const std::string run = unique_run(std::string("alive_") + vendor_name(pair.writer) + "_" + vendor_name(pair.reader));
  std::optional<Participant> created;
  try {
    created.emplace(child_options(pair.reader, pair.domain, run, "-", pair.shared));
  } catch (const Error& e) {
    if (std::string(e.what()).find("already uses profiles file") == std::string::npos) throw;
    GTEST_SKIP() << "needs a process of its own (run it alone or through ctest): " << e.what();
  }
  auto weights = created->reader<PolicyWeights>();
  // Two writer processes: `doomed` is stopped, continued and killed; `other` lives on.
  const std::string spec = child_spec(pair.writer, pair.domain, run, "-", pair.shared);
  struct Guard {
    pid_t pid;
    std::chrono::steady_clock::time_point* killed;
    ~Guard() {
      if (pid <= 0) return;
      kill(pid, SIGKILL);
      reap(pid, 5s);
      *killed = std::chrono::steady_clock::now();
    }
  } doomed{spawn_child(spec, "DdsChild.DISABLED_WeightsWriterThatStays"), &last_kill_};
  ASSERT_GT(doomed.pid, 0) << "cannot spawn the child writer";
  PolicyWeights got;
  WriterId doomed_writer = 0, other_writer = 0;
  ASSERT_TRUE(weights.take(got, 15s, doomed_writer)) << "no weights from the first child writer";
  Guard other{spawn_child(spec, "DdsChild.DISABLED_WeightsWriterThatStays"), &last_kill_};
  ASSERT_GT(other.pid, 0) << "cannot spawn the second child writer";
  const auto until = std::chrono::steady_clock::now() + 15s;
  for (WriterId from = 0; other_writer == 0 && std::chrono::steady_clock::now() < until;) {
    if (weights.take(got, 1s, from) && from != doomed_writer) other_writer = from;
  }
  ASSERT_NE(other_writer, 0u) << "no weights from the second child writer";
  const auto alive = [&] { return weights.writer_alive(doomed_writer); };
  ASSERT_TRUE(alive() && weights.writer_alive(other_writer)) << "a writer of a sample just taken is not alive";

  ASSERT_EQ(kill(doomed.pid, SIGSTOP), 0);
  const auto lapsed = seconds_until(alive, false, 8s);
  ASSERT_TRUE(lapsed) << "the stopped child's writer still counts as alive after 8 s";
  EXPECT_LE(*lapsed, 4.0) << "its 2 s lease lapsed after " << *lapsed << " s";
  EXPECT_EQ(weights.matched(), 2u) << "not alive, but its participant should still be matched";
  EXPECT_TRUE(weights.writer_alive(other_writer));
  std::cout << vendor_name(pair.writer) << " -> " << vendor_name(pair.reader) << ": stopped writer not alive after "
            << *lapsed << " s";

  ASSERT_EQ(kill(doomed.pid, SIGCONT), 0);
  const auto back = seconds_until(alive, true, 8s);
  EXPECT_TRUE(back) << "the continued child's writer is still not alive after 8 s";
  if (back) std::cout << ", alive again " << *back << " s after SIGCONT";

  ASSERT_EQ(kill(doomed.pid, SIGKILL), 0);
  const auto gone = seconds_until(alive, false, 8s);
  ASSERT_TRUE(gone) << "the killed child's writer still counts as alive after 8 s";
  EXPECT_LE(*gone, 4.0);
  EXPECT_TRUE(weights.writer_alive(other_writer)) << "the other child's writer is alive";
  std::cout << ", killed: not alive after " << *gone << " s; the other writer alive throughout\n";
}

INSTANTIATE_TEST_SUITE_P(Pairs, WriterLiveliness,
                         ::testing::Values(LivelinessPair{Vendor::kFastDds, Vendor::kFastDds, 154},
                                           LivelinessPair{Vendor::kCycloneDds, Vendor::kCycloneDds, 155},
                                           LivelinessPair{Vendor::kFastDds, Vendor::kCycloneDds, 156},
                                           LivelinessPair{Vendor::kCycloneDds, Vendor::kFastDds, 157},
                                           // No Fast DDS data-sharing pair (domain 158): its reader's
                                           // DataSharingListener can spin for good after a writer is
                                           // stopped, continued and killed (seen 2 runs in 9 here, and
                                           // in CI), and the reader's deletion then never returns. It is
                                           // Fast DDS 2.9's ReaderPool::get_next_unread_payload(), fixed
                                           // upstream in eProsima/Fast-DDS#6490 (2026), not in Debian 12.
                                           LivelinessPair{Vendor::kCycloneDds, Vendor::kCycloneDds, 159, true}),
                         [](const ::testing::TestParamInfo<LivelinessPair>& p) {
                           return std::string(vendor_name(p.param.writer)) + "_to_" + vendor_name(p.param.reader) +
                                  (p.param.shared ? "_size_known" : "");
                         });

}  // namespace
}  // namespace tdaher::dds::test
