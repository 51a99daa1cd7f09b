#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "tdaher/config/config.h"

namespace tdaher::config {
namespace {

// Writes `yaml` to a temporary file for the duration of a test.
class TempYaml {
 public:
  explicit TempYaml(const std::string& yaml)
      : path_(std::filesystem::temp_directory_path() /
              ("tdaher_config_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".yaml")) {
    std::ofstream(path_) << yaml;
  }
  ~TempYaml() { std::filesystem::remove(path_); }
  std::string path() const { return path_.string(); }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

// The message of the ConfigError that loading `yaml` (with overrides) throws.
std::string error_of(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  TempYaml file(yaml);
  try {
    load(file.path(), overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// Not silent defaults: an empty file, and a key given twice (YAML would keep one of them quietly).
TEST(ConfigTest, AnEmptyFileAndAKeyGivenTwiceAreErrors) {
  EXPECT_NE(error_of("").find(": the config file is empty (no keys"), std::string::npos) << error_of("");
  EXPECT_NE(error_of("# only a comment\n").find("is empty"), std::string::npos);
  EXPECT_NE(error_of("train:\n  epochs: 3\n  epochs: 5\n").find(": key 'train.epochs' is given twice"),
            std::string::npos)
      << error_of("train:\n  epochs: 3\n  epochs: 5\n");
  EXPECT_NE(error_of("task: FetchPush\ntask: FetchReach\n").find("key 'task' is given twice"), std::string::npos);
  EXPECT_NE(error_of("ddpg:\n  hidden: 64\nddpg:\n  layers: 2\n").find("key 'ddpg' is given twice"), std::string::npos);
  EXPECT_EQ(error_of("task: FetchReach\n"), "(no error)");
}

// An exponent beyond the key's type is refused before any cast (a double above the integer's
// range does not convert: undefined behaviour, the sanitizers' kind of find).
TEST(ConfigTest, ExponentsBeyondAnIntegersRangeAreErrors) {
  EXPECT_THROW(from_overrides({"seed=1e300"}), ConfigError);
  EXPECT_THROW(from_overrides({"train.epochs=1e300"}), ConfigError);
  EXPECT_THROW(from_overrides({"train.max_env_steps=1e19"}), ConfigError);
  EXPECT_EQ(from_overrides({"seed=1e6"}).seed, 1000000u);
}

// The fuzzer's find: YAML's complex keys ("? [a, b]") made yaml-cpp's conversion error escape.
TEST(ConfigTest, AKeyThatIsAMappingOrAListIsAnError) {
  EXPECT_NE(error_of("task: FetchReach\n? [a, b]\n: 1\n")
                .find(": a key at the top level is a mapping or a list (line 2), not a name"),
            std::string::npos)
      << error_of("task: FetchReach\n? [a, b]\n: 1\n");
  EXPECT_NE(error_of("train:\n  ? {x: 1}\n  : 3\n").find("a key under 'train' is a mapping or a list"),
            std::string::npos)
      << error_of("train:\n  ? {x: 1}\n  : 3\n");
}

TEST(ConfigTest, ShippedConfigsLoad) {
  for (const char* name : {"fetch_reach", "fetch_push", "fetch_push_fast", "fetch_slide", "fetch_slide_fast",
                           "fetch_pick_and_place", "fetch_pick_and_place_fast"}) {
    const RunConfig c = load(std::string(TDAHER_CONFIG_DIR) + "/" + name + ".yaml");
    EXPECT_EQ(c.her.strategy, "future") << name;
    EXPECT_EQ(c.her.replay_k, 4) << name;
    EXPECT_FLOAT_EQ(c.ddpg.gamma, 0.98f) << name;
  }
  EXPECT_EQ(load(std::string(TDAHER_CONFIG_DIR) + "/fetch_reach.yaml").train.cycles_per_epoch, 10);
}

TEST(ConfigTest, DefaultsAreTheBaselinesHerOnes) {
  const RunConfig c = from_overrides({});
  EXPECT_EQ(c.ddpg.hidden, 256);
  EXPECT_EQ(c.ddpg.layers, 3);
  EXPECT_FLOAT_EQ(c.ddpg.polyak, 0.95f);
  EXPECT_FLOAT_EQ(c.ddpg.clip_return, 50.0f);
  EXPECT_DOUBLE_EQ(c.explore.random_eps, 0.3);
  EXPECT_DOUBLE_EQ(c.explore.noise_eps, 0.2);
  EXPECT_EQ(c.train.batches_per_cycle, 40);
  EXPECT_EQ(c.replay.capacity, 1000000);
}

TEST(ConfigTest, OverridesApplyOnTopOfTheFile) {
  TempYaml file("task: FetchPush\ntrain:\n  epochs: 7\n");
  const RunConfig c = load(file.path(), {"train.epochs=3", "ddpg.actor_lr=0.0005", "her.strategy=none", "seed=42"});
  EXPECT_EQ(c.task, "FetchPush");
  EXPECT_EQ(c.train.epochs, 3);
  EXPECT_FLOAT_EQ(c.ddpg.actor_lr, 0.0005f);
  EXPECT_EQ(c.her.strategy, "none");
  EXPECT_EQ(c.seed, 42u);
}

TEST(ConfigTest, UnknownKeysNameTheFileTheKeyAndTheKnownOnes) {
  const std::string file_error = error_of("ddpg:\n  hiden: 64\n");
  EXPECT_NE(file_error.find(".yaml"), std::string::npos) << file_error;
  EXPECT_NE(file_error.find("unknown key 'ddpg.hiden'"), std::string::npos) << file_error;
  EXPECT_NE(file_error.find("hidden"), std::string::npos) << file_error;  // suggests the known keys

  const std::string top = error_of("tsak: FetchPush\n");
  EXPECT_NE(top.find("unknown key 'tsak'"), std::string::npos) << top;
  EXPECT_NE(top.find("task"), std::string::npos) << top;

  // An unknown section lists the keys of the nearest known one: here the top level.
  const std::string section = error_of("task: FetchReach\n", {"foo.bar=1"});
  EXPECT_NE(section.find("unknown key 'foo.bar' (known keys: "), std::string::npos) << section;
  EXPECT_NE(section.find("ddpg"), std::string::npos) << section;
  const std::string nested = error_of("task: FetchReach\n", {"dds.security.nope=1"});
  EXPECT_NE(nested.find("under dds.security: "), std::string::npos) << nested;
  EXPECT_NE(nested.find("enabled"), std::string::npos) << nested;

  const std::string set_error = error_of("task: FetchReach\n", {"train.epochz=3"});
  EXPECT_NE(set_error.find("--set train.epochz"), std::string::npos) << set_error;
  EXPECT_NE(error_of("task: FetchReach\n", {"train.epochs"}).find("key.path=value"), std::string::npos);
}

TEST(ConfigTest, WrongTypesAndRangesSayWhatWasExpected) {
  const std::string type = error_of("ddpg:\n  hidden: lots\n");
  EXPECT_NE(type.find("'ddpg.hidden' expects an integer"), std::string::npos) << type;
  EXPECT_NE(type.find("got 'lots'"), std::string::npos) << type;

  const std::string fraction = error_of("train:\n  batch_size: 3.5\n");
  EXPECT_NE(fraction.find("train.batch_size"), std::string::npos) << fraction;

  const std::string range = error_of("task: FetchReach\n", {"explore.random_eps=1.5"});
  EXPECT_NE(range.find("--set explore.random_eps expects a number in [0, 1], got '1.5'"), std::string::npos) << range;

  const std::string choice = error_of("task: FetchFly\n");
  EXPECT_NE(choice.find("one of FetchReach, FetchPush, FetchSlide, FetchPickAndPlace"), std::string::npos) << choice;

  const std::string nested = error_of("train: 5\n");
  EXPECT_NE(nested.find("'train' expects a mapping"), std::string::npos) << nested;

  const std::string broken = error_of("train: [1, 2\n");
  EXPECT_NE(broken.find("not valid YAML"), std::string::npos) << broken;

  try {
    load("/nonexistent/run.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/run.yaml: cannot read"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, IntegersMayBeWrittenInExponentForm) {
  TempYaml file("replay:\n  capacity: 1e6\n");
  EXPECT_EQ(load(file.path()).replay.capacity, 1000000);
}

TEST(ConfigTest, ResolvedYamlRoundTrips) {
  const RunConfig c = from_overrides({"task=FetchSlide", "ddpg.critic_lr=0.0003", "train.max_env_steps=12345"});
  TempYaml file(to_yaml(c));
  const RunConfig back = load(file.path());
  EXPECT_EQ(to_yaml(back), to_yaml(c));
  EXPECT_EQ(back.ddpg.critic_lr, 0.0003f);  // the learner's float, read back exactly
  EXPECT_NE(to_yaml(c).find("critic_lr: 0.0003\n"), std::string::npos) << "written as typed, not 0.000300000014";
  EXPECT_EQ(back.train.max_env_steps, 12345);
}

TEST(ConfigTest, ReferenceListsEveryKey) {
  const std::string ref = reference();
  for (const char* key :
       {"task", "seed", "train.batch_size", "ddpg.polyak", "explore.noise_eps", "her.replay_k", "replay.capacity"}) {
    EXPECT_NE(ref.find(std::string(key) + " ("), std::string::npos) << key;
  }
}

// The multi-host keys: lists of IPv4 addresses from a YAML sequence or a comma-separated --set.
TEST(ConfigTest, DdsAddressListsFromYamlAndSet) {
  TempYaml file("dds:\n  peers: [10.0.0.1, 10.0.0.2]\n  transport: udp\n");
  RunConfig c = load(file.path());
  EXPECT_EQ(c.dds.peers, (std::vector<std::string>{"10.0.0.1", "10.0.0.2"}));
  EXPECT_TRUE(c.dds.interfaces.empty());
  EXPECT_EQ(c.dds.transport, "udp");
  EXPECT_EQ(c.dds.profile, "");
  c = load(file.path(), {"dds.peers=10.0.0.7, 10.0.0.8", "dds.interfaces=192.168.1.4", "dds.profile=/x/p.xml"});
  EXPECT_EQ(c.dds.peers, (std::vector<std::string>{"10.0.0.7", "10.0.0.8"}));
  EXPECT_EQ(c.dds.interfaces, (std::vector<std::string>{"192.168.1.4"}));
  EXPECT_EQ(c.dds.profile, "/x/p.xml");
  EXPECT_TRUE(load(file.path(), {"dds.peers="}).dds.peers.empty());
  EXPECT_TRUE(from_overrides({}).dds.peers.empty());
  EXPECT_EQ(from_overrides({}).dds.transport, "shm");

  // The list survives the resolved YAML (a sequence there), empty or not.
  for (const char* peers : {"dds.peers=10.1.2.3,10.1.2.4", "dds.peers="}) {
    const RunConfig d = from_overrides({peers, "dds.transport=udp"});
    TempYaml resolved(to_yaml(d));
    const RunConfig back = load(resolved.path());
    EXPECT_EQ(back.dds.peers, d.dds.peers);
    EXPECT_EQ(to_yaml(back), to_yaml(d));
  }

  const std::string bad = error_of("dds:\n  peers: [10.0.0.1, 10.0.0.300]\n");
  EXPECT_NE(bad.find(": key 'dds.peers' expects a list of IPv4 addresses, got '10.0.0.300' (item 2)"),
            std::string::npos)
      << bad;
  EXPECT_NE(error_of("task: FetchReach\n", {"dds.interfaces=eth0"})
                .find("--set dds.interfaces expects a list of IPv4 addresses, got 'eth0' (item 1)"),
            std::string::npos);
  EXPECT_NE(error_of("dds:\n  peers: {a: 1}\n").find("'dds.peers' expects a list of IPv4 addresses, got a map"),
            std::string::npos);
  EXPECT_NE(error_of("dds:\n  transport: tcp\n").find("'dds.transport' expects a string, one of shm, udp, got 'tcp'"),
            std::string::npos);
  EXPECT_NE(reference().find("dds.peers (a list of IPv4 addresses; default []):"), std::string::npos) << reference();
}

// dds.max_message_size: 0 (the profile's) or 1024..65500; not with Fast DDS Security, whose
// handshake does not fragment.
TEST(ConfigTest, DdsMaxMessageSize) {
  EXPECT_EQ(from_overrides({}).dds.max_message_size, 0);
  EXPECT_EQ(from_overrides({"dds.max_message_size=1472"}).dds.max_message_size, 1472);
  EXPECT_NE(error_of("task: FetchReach\n", {"dds.max_message_size=512"})
                .find("key 'dds.max_message_size' expects 0 (the profile's) or an integer in [1024, 65500], got 512"),
            std::string::npos);
  EXPECT_NE(
      error_of("dds:\n  max_message_size: 70000\n").find("'dds.max_message_size' expects an integer in [0, 65500]"),
      std::string::npos);
  const std::vector<std::string> secured = {"dds.max_message_size=1472", "dds.security.enabled=true"};
  EXPECT_NE(error_of("task: FetchReach\n", secured).find("dds.max_message_size 1472 with dds.security on Fast DDS"),
            std::string::npos);
  std::vector<std::string> cyclone = secured;
  cyclone.push_back("dds.vendor=cyclonedds");
  EXPECT_EQ(from_overrides(cyclone).dds.max_message_size, 1472);
}

// An ensemble's target subset is at most its critics; twin critics are not an ensemble.
TEST(ConfigTest, EnsembleCritics) {
  const RunConfig redq = from_overrides({"ddpg.critics=5", "ddpg.target_critics=2"});
  EXPECT_EQ(redq.ddpg.critics, 5);
  EXPECT_EQ(redq.ddpg.target_critics, 2);
  EXPECT_NE(error_of("task: FetchSlide\n", {"ddpg.critics=2", "ddpg.target_critics=3"})
                .find("ddpg.target_critics 3 exceeds ddpg.critics 2"),
            std::string::npos);
  EXPECT_NE(error_of("task: FetchSlide\n", {"ddpg.twin_critics=true", "ddpg.critics=3"})
                .find("ddpg.twin_critics with ddpg.critics 3 and ddpg.target_critics 0: choose one"),
            std::string::npos);
  // The relay alternates task and reach updates: an even policy delay would never step on a task batch.
  EXPECT_NE(error_of("task: FetchPush\n", {"her.relay=true", "ddpg.actor_every=2"})
                .find("ddpg.actor_every 2 with her.relay: the relay's updates alternate task and reach batches"),
            std::string::npos);
  EXPECT_EQ(from_overrides({"task=FetchPush", "her.relay=true", "ddpg.actor_every=3"}).ddpg.actor_every, 3);
  EXPECT_NE(error_of("ddpg:\n  critics: 0\n").find("'ddpg.critics' expects an integer in [1, 16]"), std::string::npos);
}

}  // namespace
}  // namespace tdaher::config
