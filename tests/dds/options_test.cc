// Option checks that need no network: vendor names, run names, domain ids, profile files, and
// the multi-host options on loopback (domains 120-121; tests/nodes/multihost_netns_test.sh runs
// them across two network namespaces).
#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "dds_test_util.h"

namespace tdaher::dds::test {

namespace {

void expect_error(const ParticipantOptions& o, const std::string& needle) {
  try {
    Participant p(o);
    FAIL() << "expected an Error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message was: " << e.what();
  }
}

TEST(DdsOptions, VendorNames) {
  EXPECT_EQ(parse_vendor("fastdds"), Vendor::kFastDds);
  EXPECT_EQ(parse_vendor("cyclonedds"), Vendor::kCycloneDds);
  EXPECT_STREQ(vendor_name(Vendor::kCycloneDds), "cyclonedds");
  try {
    parse_vendor("rti");
    FAIL() << "rti accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown DDS vendor 'rti' (expected fastdds | cyclonedds)");
  }
}

TEST(DdsOptions, TopicNamesCarryTheRun) {
  EXPECT_EQ(topic_name<Episode>("reach1"), "reach1/episodes");
  EXPECT_EQ(topic_name<PolicyWeights>("reach1"), "reach1/weights");
  EXPECT_EQ(topic_name<BatchRequest>("reach1"), "reach1/batch_requests");
  EXPECT_EQ(topic_name<Batch>("reach1"), "reach1/batches");
  EXPECT_EQ(topic_name<NodeStatus>("reach1"), "reach1/status");
  EXPECT_EQ(topic_name<EvalResult>("reach1"), "reach1/eval");
}

// Every name a user can type maps to a topic prefix that Cyclone DDS 0.10 accepts
// ([A-Za-z_/][A-Za-z0-9_/]*), the same on both vendors; distinct names give distinct prefixes.
TEST(DdsOptions, RunNamesMapToTopicPrefixesBothVendorsAccept) {
  EXPECT_EQ(topic_prefix("reach1"), "reach1");
  EXPECT_EQ(topic_prefix("Fetch_Reach"), "Fetch_Reach");
  EXPECT_EQ(topic_prefix("FetchReach-seed0"), "FetchReach/hseed0");
  EXPECT_EQ(topic_prefix("tmp.Ab3x"), "tmp/pAb3x");
  EXPECT_EQ(topic_prefix("2024.run"), "/2024/prun");
  EXPECT_EQ(topic_name<Batch>("FetchReach-seed0"), "FetchReach/hseed0/batches");
  const std::vector<std::string> names = {"a-b", "a.b", "a_b", "ab", "a-.b", "a.-b", "-",   ".",
                                          "_",   "0",   "_0",  "a0", "0a",   "a-hb", "a/hb" /* refused */};
  std::set<std::string> prefixes;
  std::size_t valid = 0;
  for (const std::string& n : names) {
    if (n.find('/') != std::string::npos) {
      EXPECT_THROW(topic_prefix(n), Error);
      continue;
    }
    ++valid;
    const std::string p = topic_prefix(n);
    prefixes.insert(p);
    const std::string topic = p + "/episodes";
    ASSERT_FALSE(topic[0] >= '0' && topic[0] <= '9') << topic;
    for (char c : topic) {
      EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/') << topic;
    }
  }
  EXPECT_EQ(prefixes.size(), valid) << "two run names share a topic prefix";
  EXPECT_NO_THROW(check_run_name(std::string(kMaxRunName, 'r')));
  try {
    check_run_name(std::string(kMaxRunName + 1, 'r'));
    FAIL() << "a run name of " << kMaxRunName + 1 << " characters was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at most 100 fit in a DDS topic name"), std::string::npos) << e.what();
  }
}

// The names Cyclone DDS 0.10 refuses as they are (a '-', a '.', a leading digit) make real topics
// on both vendors.
TEST(DdsOptions, AwkwardRunNamesCreateTopicsOnBothVendors) {
  for (Vendor v : {Vendor::kFastDds, Vendor::kCycloneDds}) {
    for (const std::string run : {"FetchReach-seed0", "tmp.x8Yz", "2024-run.1"}) {
      Participant p(options(v, 63, run));
      EXPECT_NO_THROW({
        auto w = p.writer<Episode>();
        auto r = p.reader<EvalResult>();
      }) << vendor_name(v)
         << " run " << run;
    }
  }
  remove_leftover_shm(63);
}

TEST(DdsOptions, DefaultProfilesExist) {
  for (Vendor v : {Vendor::kFastDds, Vendor::kCycloneDds}) {
    const std::string path = profile_path(options(v, 0, "x"));
    EXPECT_TRUE(std::filesystem::is_regular_file(path)) << path;
    EXPECT_NE(path.find(std::string("deploy/dds/") + vendor_name(v) + "_local.xml"), std::string::npos) << path;
  }
}

TEST(DdsOptions, BadOptionsAreRefusedClearly) {
  for (Vendor v : {Vendor::kFastDds, Vendor::kCycloneDds}) {
    expect_error(options(v, 231, "r"), "domain id 231 is out of range");
    expect_error(options(v, 60, ""), "needs a run name");
    expect_error(options(v, 60, "a/b"), "run name 'a/b'");
    ParticipantOptions o = options(v, 60, "r");
    o.profile = "/nonexistent/profile.xml";
    expect_error(o, "'/nonexistent/profile.xml' is not a readable file");
    o = options(v, 60, "r");
    o.peers = {"not-an-address"};
    expect_error(o, "peer 'not-an-address' is not an IPv4 address");
    o = options(v, 60, "r");
    o.interfaces = {"127.0.0.1", "lo"};
    expect_error(o, "interface 'lo' is not an IPv4 address");
    o.interfaces = {"10.255.255.254"};  // TEST-NET-style address no host here has
    expect_error(o, "interface '10.255.255.254' is not an address of this host (it has: 127.0.0.1");
    o = options(v, 60, "r");
    o.max_message_size = 512;
    expect_error(o, "max message size 512 is out of range 1024..65500 (0: the profile's)");
  }
  // Fast DDS does not fragment its security handshake, whose messages would not fit.
  ParticipantOptions o = options(Vendor::kFastDds, 60, "r");
  o.max_message_size = 1472;
  o.security = {"/ca.pem", "/node.pem", "/node.key", "/governance.p7s", "/permissions.p7s"};
  expect_error(o, "max message size 1472 with DDS Security");
}

// Fast DDS port files of `domain` in /dev/shm: RTPS ports 7400 + 250 d + [0, 250). The domain is
// this test's own, so any such file is its participants'.
int shm_port_files(int domain) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("fastrtps_port", 0) != 0 || name.size() < 14) continue;
    const int port = std::atoi(name.c_str() + 13);
    n += port >= 7400 + 250 * domain && port < 7650 + 250 * domain;
  }
  return n;
}

// A writer and a reader of one participant each, matched and one sample through.
void exchange(const ParticipantOptions& o) {
  Participant a(o), b(o);
  auto w = a.writer<BatchRequest>();
  auto r = b.reader<BatchRequest>();
  ASSERT_TRUE(w.wait_for_matched(1, kMatchTimeout)) << vendor_name(o.vendor);
  ASSERT_TRUE(r.wait_for_matched(1, kMatchTimeout)) << vendor_name(o.vendor);
  ASSERT_TRUE(w.write(BatchRequest{o.run, 3, 11}));
  BatchRequest got;
  ASSERT_TRUE(r.take(got, kTakeTimeout)) << vendor_name(o.vendor);
  EXPECT_EQ(got, (BatchRequest{o.run, 3, 11}));
}

// udp_only means no shared memory at all: Fast DDS creates no port files, with the profile's
// transports or with the ones built for `interfaces`. The default (shm) does create them.
TEST(DdsMultiHostOptions, FastDdsUdpOnlyUsesNoSharedMemory) {
  constexpr int kDomain = 120;
  remove_leftover_shm(kDomain);
  ParticipantOptions o = options(Vendor::kFastDds, kDomain, unique_run("udp_only"));
  {
    Participant p(o);
    auto r = p.reader<BatchRequest>();
    EXPECT_GT(shm_port_files(kDomain), 0) << "the default profile uses shared memory";
  }
  o.udp_only = true;
  for (const std::vector<std::string>& interfaces : {std::vector<std::string>{}, {"127.0.0.1"}}) {
    o.interfaces = interfaces;
    {
      Participant p(o);
      auto r = p.reader<BatchRequest>();
      EXPECT_EQ(shm_port_files(kDomain), 0) << interfaces.size() << " interfaces";
    }
    exchange(o);
    EXPECT_EQ(shm_port_files(kDomain), 0);
  }
  o.udp_only = false;  // interfaces with shared memory
  {
    Participant p(o);
    auto r = p.reader<BatchRequest>();
    EXPECT_GT(shm_port_files(kDomain), 0);
  }
  exchange(o);
  remove_leftover_shm(kDomain);
}

// A known weights size (what every node of a run sets) bounds the Fast DDS weights writer: it
// shares its pool in /dev/shm and refuses a larger sample clearly. Not with udp_only (it stands
// for other hosts); Cyclone ignores the size (domains 151, 152).
TEST(DdsOptions, KnownWeightsSizeBoundsTheFastDdsWriter) {
  struct Case {
    Vendor vendor;
    int domain;
    bool udp_only;
    bool bounded;  // the writer shares and refuses more than the size
  };
  for (const auto& [vendor, domain, udp_only, bounded] :
       {Case{Vendor::kFastDds, 151, false, true}, Case{Vendor::kFastDds, 151, true, false},
        Case{Vendor::kCycloneDds, 152, false, false}}) {
    const std::string what = std::string(vendor_name(vendor)) + (udp_only ? " udp only" : "");
    ParticipantOptions o = options(vendor, domain, unique_run("weights_size"));
    o.policy_weights_floats = 1000;
    o.udp_only = udp_only;
    {
      Participant a(o), b(o);
      auto w = a.writer<PolicyWeights>();
      auto r = b.reader<PolicyWeights>();
      EXPECT_EQ(mapped_writer_pools(::getpid()) > 0, bounded) << what;
      ASSERT_TRUE(w.wait_for_matched(1, kMatchTimeout)) << what;
      const PolicyWeights fits = make_weights(std::string(kMaxRunName, 'r'), 1, 1000);  // the longest run name too
      ASSERT_TRUE(w.write(fits)) << what;
      PolicyWeights got;
      ASSERT_TRUE(r.take(got, kTakeTimeout)) << what;
      EXPECT_EQ(got, fits) << what;
      const PolicyWeights larger = make_weights(o.run, 2, 1001);
      if (bounded) {
        try {
          (void)w.write(larger);
          ADD_FAILURE() << what << ": 1001 params written by a writer made for 1000";
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("1001 params"), std::string::npos) << e.what();
          EXPECT_NE(std::string(e.what()).find("at most 1000"), std::string::npos) << e.what();
        }
      } else {
        ASSERT_TRUE(w.write(larger)) << what;
        ASSERT_TRUE(r.take(got, kTakeTimeout)) << what;
        EXPECT_EQ(got, larger) << what;
      }
    }
    EXPECT_EQ(mapped_writer_pools(::getpid()), 0) << what << ": the pool outlived its writer";
    remove_leftover_shm(domain);
  }
}

// Cyclone 0.10 appends a config fragment's NetworkInterface to the profile's, so `interfaces`
// must take the profile's <Interfaces> (and loopback <Peers>) out. A user profile that traces its
// config shows what Cyclone ended up with.
TEST(DdsMultiHostOptions, CycloneInterfacesReplaceTheProfiles) {
  constexpr int kDomain = 121;
  const std::string run = unique_run("cyc_interfaces");
  const std::string dir = (std::filesystem::temp_directory_path() / run).string();
  std::filesystem::create_directories(dir);
  std::ifstream in(profile_path(options(Vendor::kCycloneDds, 0, "x")));
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string trace = dir + "/config.log";
  const auto at = xml.find("</Domain>");
  ASSERT_NE(at, std::string::npos);
  xml.insert(at, "<Tracing><Category>config</Category><OutputFile>" + trace + "</OutputFile></Tracing>");
  const std::string profile = dir + "/traced.xml";
  std::ofstream(profile) << xml;

  ParticipantOptions o = options(Vendor::kCycloneDds, kDomain, run);
  o.profile = profile;
  o.interfaces = {"127.0.0.1"};
  o.peers = {"127.0.0.2"};
  o.udp_only = true;
  exchange(o);
  std::ifstream log(trace);
  std::stringstream text;
  text << log.rdbuf();
  const std::string config = text.str();
  EXPECT_NE(config.find("NetworkInterface[@address]: 127.0.0.1 {2}"), std::string::npos) << config;
  EXPECT_EQ(config.find("NetworkInterface[@name]: lo"), std::string::npos) << "the profile's lo was kept";
  // {1}: set by the profile (source 1), {2}: by the options' fragment.
  EXPECT_NE(config.find("Peers/Peer[@Address]: 127.0.0.1 {2}"), std::string::npos);  // this host's other processes
  EXPECT_NE(config.find("Peers/Peer[@Address]: 127.0.0.2 {2}"), std::string::npos);
  EXPECT_EQ(config.find("Peers/Peer[@Address]: 127.0.0.1 {1}"), std::string::npos) << "the profile's peer was kept";
  EXPECT_NE(config.find("AllowMulticast/#text: false"), std::string::npos) << "the rest of the profile stays";
  EXPECT_NE(config.find("MaxMessageSize/#text: 65500 B"), std::string::npos);
  EXPECT_NE(config.find("SharedMemory/Enable/#text: false"), std::string::npos);

  // The deprecated single-address element cannot be combined with a replacement.
  std::string old = xml;
  old.insert(old.find("</General>"), "<NetworkInterfaceAddress>127.0.0.1</NetworkInterfaceAddress>");
  std::ofstream(profile) << old;
  expect_error(o, "sets General/NetworkInterfaceAddress");
  std::filesystem::remove_all(dir);
}

// Datagrams of at most the MTU (max_message_size 1472: no IP fragments between hosts) still carry
// a 1 MiB weights sample whole, as RTPS fragments, on both vendors; Cyclone's config shows the
// options' sizes over the profile's 64 KB (domains 146, 147).
TEST(DdsMultiHostOptions, SmallDatagramsCarryAMegabyteSample) {
  struct Case {
    Vendor vendor;
    int domain;
    bool interfaces;  // false: the profile's transports (Fast DDS sizes a copy of its UDP one)
  };
  for (const auto& [vendor, domain, interfaces] :
       {Case{Vendor::kFastDds, 146, true}, Case{Vendor::kFastDds, 146, false}, Case{Vendor::kCycloneDds, 147, true}}) {
    const std::string run = unique_run("small_datagrams");
    ParticipantOptions o = options(vendor, domain, run);
    if (interfaces) o.interfaces = {"127.0.0.1"};
    o.udp_only = true;
    o.max_message_size = 1472;
    const std::string dir = (std::filesystem::temp_directory_path() / run).string();
    const std::string trace = dir + "/config.log";
    if (vendor == Vendor::kCycloneDds) {
      std::filesystem::create_directories(dir);
      std::ifstream in(profile_path(o));
      std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      xml.insert(xml.find("</Domain>"),
                 "<Tracing><Category>config</Category><OutputFile>" + trace + "</OutputFile></Tracing>");
      o.profile = dir + "/traced.xml";
      std::ofstream(o.profile) << xml;
    }
    {
      Participant a(o), b(o);
      auto w = a.writer<PolicyWeights>();
      auto r = b.reader<PolicyWeights>();
      ASSERT_TRUE(w.wait_for_matched(1, kMatchTimeout)) << vendor_name(vendor);
      ASSERT_TRUE(r.wait_for_matched(1, kMatchTimeout)) << vendor_name(vendor);
      const PolicyWeights sent = make_weights(run, 5, kMegabyteFloats);
      ASSERT_TRUE(w.write(sent));
      PolicyWeights got;
      ASSERT_TRUE(r.take(got, kTakeTimeout)) << vendor_name(vendor);
      EXPECT_EQ(got, sent) << vendor_name(vendor);
    }
    if (vendor == Vendor::kCycloneDds) {
      std::ifstream log(trace);
      std::stringstream text;
      text << log.rdbuf();
      EXPECT_NE(text.str().find("MaxMessageSize/#text: 1472 B {1,2}"), std::string::npos) << text.str();
      EXPECT_NE(text.str().find("FragmentSize/#text: 1344 B {1,2}"), std::string::npos);
      std::filesystem::remove_all(dir);
    }
  }
}

// Fast DDS keeps profiles by name process-wide: a second file must be an error, not ignored.
TEST(DdsOptions, FastDdsRefusesASecondProfilesFile) {
  const ParticipantOptions first = options(Vendor::kFastDds, 62, unique_run("second_profile"));
  const std::string copy = (std::filesystem::temp_directory_path() / (first.run + ".xml")).string();
  std::filesystem::copy_file(profile_path(first), copy, std::filesystem::copy_options::overwrite_existing);
  {
    Participant a(first);
    ParticipantOptions second = first;
    second.profile = copy;
    expect_error(second, "already uses profiles file");
  }
  std::filesystem::remove(copy);
  remove_leftover_shm(62);
}

// The helper the vendor tests' TearDown calls: removes dead owners' files, keeps live ones.
TEST(DdsShmCleanup, RemovesOnlyZombies) {
  const std::string base = "/dev/shm/fastrtps_tdahertest" + std::to_string(::getpid());
  for (const char* which : {"_dead", "_live"}) {
    for (const char* suffix : {"", "_el"}) {
      const int fd = open((base + which + suffix).c_str(), O_CREAT | O_RDONLY, 0644);
      ASSERT_GE(fd, 0) << "cannot create " << base << which << suffix;
      close(fd);
    }
  }
  // Age both past the 10 s guard that protects files being created by concurrent tests.
  const timespec old[2] = {{time(nullptr) - 60, 0}, {time(nullptr) - 60, 0}};
  for (const char* f : {"_dead", "_dead_el", "_live", "_live_el"}) utimensat(AT_FDCWD, (base + f).c_str(), old, 0);
  const int live = open((base + "_live_el").c_str(), O_RDONLY);
  ASSERT_EQ(flock(live, LOCK_EX | LOCK_NB), 0);
  remove_leftover_shm();
  EXPECT_FALSE(std::filesystem::exists(base + "_dead"));
  EXPECT_FALSE(std::filesystem::exists(base + "_dead_el"));
  EXPECT_TRUE(std::filesystem::exists(base + "_live"));
  EXPECT_TRUE(std::filesystem::exists(base + "_live_el"));
  close(live);
  remove_leftover_shm();
  EXPECT_FALSE(std::filesystem::exists(base + "_live_el"));

  // A fresh unlocked file may belong to a participant starting right now: kept.
  close(open((base + "_fresh_el").c_str(), O_CREAT | O_RDONLY, 0644));
  remove_leftover_shm();
  EXPECT_TRUE(std::filesystem::exists(base + "_fresh_el"));
  std::filesystem::remove(base + "_fresh_el");

  // Data-sharing pools have no lock: one that no process maps is removed once older than 10 s.
  const std::string pool = "/dev/shm/fast_datasharing_tdahertest" + std::to_string(::getpid());
  for (const char* which : {"_dead", "_mapped", "_fresh"}) {
    const int fd = open((pool + which).c_str(), O_CREAT | O_RDWR, 0644);
    ASSERT_GE(fd, 0) << "cannot create " << pool << which;
    ASSERT_EQ(ftruncate(fd, 4096), 0);
    close(fd);
  }
  for (const char* f : {"_dead", "_mapped"}) utimensat(AT_FDCWD, (pool + f).c_str(), old, 0);
  const int mapped_fd = open((pool + "_mapped").c_str(), O_RDWR);
  void* map = mmap(nullptr, 4096, PROT_READ, MAP_SHARED, mapped_fd, 0);
  close(mapped_fd);
  ASSERT_NE(map, MAP_FAILED);
  remove_leftover_shm();
  EXPECT_FALSE(std::filesystem::exists(pool + "_dead"));
  EXPECT_TRUE(std::filesystem::exists(pool + "_mapped"));
  EXPECT_TRUE(std::filesystem::exists(pool + "_fresh"));
  munmap(map, 4096);
  remove_leftover_shm();
  EXPECT_FALSE(std::filesystem::exists(pool + "_mapped"));
  std::filesystem::remove(pool + "_fresh");

  // A port of the test's own domain (61: ports 22650..22899) without a live lock: removed.
  const std::string port = "/dev/shm/fastrtps_port22660";
  close(open(port.c_str(), O_CREAT | O_RDONLY, 0644));
  remove_leftover_shm(61);
  EXPECT_FALSE(std::filesystem::exists(port));
}

}  // namespace
}  // namespace tdaher::dds::test
