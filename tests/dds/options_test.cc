// Option checks that need no network: vendor names, run names, domain ids, profile files.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>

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

  // A port of the test's own domain (61: ports 22650..22899) without a live lock: removed.
  const std::string port = "/dev/shm/fastrtps_port22660";
  close(open(port.c_str(), O_CREAT | O_RDONLY, 0644));
  remove_leftover_shm(61);
  EXPECT_FALSE(std::filesystem::exists(port));
}

}  // namespace
}  // namespace tdaher::dds::test
