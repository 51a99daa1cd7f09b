// `tdaher security init`: the files DDS Security needs for one run (docs/security.md), made with
// Debian's openssl command: a run CA, one identity certificate and key per node, and the
// governance and permissions documents signed by the CA. Each identity's certificate subject is
// a single CN ("tdaher-RUN-IDENTITY"), which both vendors read the same way (a multi-part subject
// is written in different orders by Fast DDS 2.9 and Cyclone DDS 0.10, as tried on Debian 12).
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "tdaher/dds/dds.h"
#include "tdaher/nodes/participant.h"

extern char** environ;

namespace tdaher::app {
namespace {

namespace fs = std::filesystem;

struct SecurityInit {
  std::string run;
  std::string out;
  int actors = 8;
  std::vector<std::string> hosts;  // the head first, then the actor hosts
};

// What one host of a multi-host run proves: the head the replay, the learner and the monitor; an
// actor host one actor process, actor workers first_actor .. first_actor + actors - 1.
struct HostShare {
  std::string host;
  std::vector<std::string> identities;
  int first_actor = 0, actors = 0;
};

// The head (hosts[0]) runs the replay and the learner; the actor workers are split into
// contiguous ranges over the other hosts (the first ones get one more where they do not divide),
// or all run on the head when it is the only host.
std::vector<HostShare> host_shares(const std::vector<std::string>& hosts, int actors) {
  std::vector<HostShare> shares;
  for (const auto& h : hosts) shares.push_back({h, {}, 0, 0});
  shares[0].identities = {"replay", "learner", "monitor"};
  const std::size_t first = hosts.size() == 1 ? 0 : 1, n = hosts.size() - first;
  int next = 0;
  for (std::size_t i = first; i < hosts.size(); ++i) {
    const int count = actors / static_cast<int>(n) + (i - first < static_cast<std::size_t>(actors) % n ? 1 : 0);
    shares[i].first_actor = next;
    shares[i].actors = count;
    shares[i].identities.push_back(nodes::actor_identity(next));
    next += count;
  }
  return shares;
}

// A host name is a file name here (DIR/hosts/HOST): letters, digits, '.', '-', '_', not "." or "..".
void check_hosts(const std::vector<std::string>& hosts, int actors) {
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    const auto& h = hosts[i];
    const bool ok =
        !h.empty() && h != "." && h != ".." && h.size() <= 253 &&
        h.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-_") == std::string::npos;
    if (!ok) throw CLI::ValidationError("--hosts", "'" + h + "' is not a host name (letters, digits, '.', '-', '_')");
    for (std::size_t j = 0; j < i; ++j) {
      if (hosts[j] == h) throw CLI::ValidationError("--hosts", "'" + h + "' is given twice");
    }
  }
  if (hosts.size() > 1 && static_cast<int>(hosts.size()) - 1 > actors) {
    throw CLI::ValidationError("--hosts", std::to_string(hosts.size() - 1) + " actor hosts for " +
                                              std::to_string(actors) +
                                              " actor workers (--actors): each actor host runs at least one");
  }
}

// DIR/hosts/HOST/: what that host's dds.security.dir must hold, and nothing more (no CA key, no
// other node's key), so that each host gets only its own secrets.
void write_host_folders(const fs::path& dir, const std::vector<HostShare>& shares) {
  for (const HostShare& share : shares) {
    const fs::path to = dir / "hosts" / share.host;
    fs::create_directories(to);
    std::vector<std::string> files = {"ca.pem", "governance.p7s", "permissions.p7s"};
    for (const auto& id : share.identities) {
      files.push_back(id + ".pem");
      files.push_back(id + ".key");
    }
    for (const auto& f : files) fs::copy_file(dir / f, to / f, fs::copy_options::overwrite_existing);
  }
}

// What each identity may write (publish) and read (subscribe), by topic: its role's in the wire
// contract (dds/messages.def).
struct Grant {
  std::string identity;
  std::vector<std::string> publish, subscribe;
};

Grant grant(const std::string& run, const std::string& identity, dds::Role role) {
  Grant g{identity, {}, {}};
  for (const dds::MessageInfo& m : dds::kMessages) {
    if (dds::has(m.writers, role)) g.publish.push_back(dds::topic_name(run, m));
    if (dds::has(m.readers, role)) g.subscribe.push_back(dds::topic_name(run, m));
  }
  return g;
}

std::vector<Grant> grants(const std::string& run, int actors) {
  // The monitor identity: tdaher monitor, and train's check for a live run.
  std::vector<Grant> g = {grant(run, "replay", dds::Role::kReplay), grant(run, "learner", dds::Role::kLearner),
                          grant(run, "monitor", dds::Role::kMonitor)};
  for (int i = 0; i < actors; ++i) g.push_back(grant(run, nodes::actor_identity(i), dds::Role::kActor));
  return g;
}

std::string subject(const std::string& run, const std::string& identity) { return "CN=tdaher-" + run + "-" + identity; }

constexpr const char* kDomains = "<domains><id_range><min>0</min><max>230</max></id_range></domains>";

// Only authenticated participants join; discovery and data are encrypted, every RTPS message signed.
std::string governance_xml() {
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )") +
         kDomains + R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string topics_xml(const char* element, const std::vector<std::string>& topics) {
  if (topics.empty()) return "";
  std::string x = std::string("        <") + element + "><topics>";
  for (const auto& t : topics) x += "<topic>" + t + "</topic>";
  return x + "</topics></" + element + ">\n";
}

std::string permissions_xml(const std::string& run, const std::vector<Grant>& grants) {
  std::string x = R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
)";
  for (const Grant& g : grants) {
    x += "    <grant name=\"" + g.identity + "\">\n      <subject_name>" + subject(run, g.identity) +
         "</subject_name>\n" +
         "      "
         "<validity><not_before>2020-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></"
         "validity>\n" +
         "      <allow_rule>\n        " + kDomains + "\n" + topics_xml("publish", g.publish) +
         topics_xml("subscribe", g.subscribe) + "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n";
  }
  return x + "  </permissions>\n</dds>\n";
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Runs openssl with `args` in `dir`, its output to dir/openssl.log; throws with that log on failure.
void openssl(const fs::path& dir, std::vector<std::string> args) {
  args.insert(args.begin(), "openssl");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = (dir / "openssl.log").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addchdir_np(&fa, dir.c_str());
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "openssl", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot run openssl (is Debian's openssl package installed?)");
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    throw std::runtime_error("openssl " + args[1] + " failed in " + dir.string() + ":\n" + text);
  }
}

void new_key(const fs::path& dir, const std::string& name) {
  openssl(dir, {"ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", name + ".key"});
}

int run_security_init(const SecurityInit& a) {
  dds::check_run_name(a.run);
  if (!a.hosts.empty()) check_hosts(a.hosts, a.actors);
  const fs::path dir = fs::absolute(a.out);
  fs::create_directories(dir);
  if (fs::exists(dir / "ca.key")) {
    throw CLI::ValidationError("--out", dir.string() + " already holds a run CA (ca.key); use another folder");
  }
  const mode_t old_mask = ::umask(077);  // keys readable by their owner only
  new_key(dir, "ca");
  openssl(dir, {"req", "-x509", "-new", "-key", "ca.key", "-sha256", "-days", "3650", "-subj",
                "/CN=tdaher-" + a.run + "-ca", "-out", "ca.pem"});
  const std::vector<Grant> g = grants(a.run, a.actors);
  for (const Grant& grant : g) {
    const std::string& id = grant.identity;
    new_key(dir, id);
    openssl(dir, {"req", "-new", "-key", id + ".key", "-subj", "/CN=tdaher-" + a.run + "-" + id, "-out", id + ".csr"});
    openssl(dir, {"x509", "-req", "-in", id + ".csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-days",
                  "3650", "-sha256", "-out", id + ".pem"});
    fs::remove(dir / (id + ".csr"));
  }
  write_text(dir / "governance.xml", governance_xml());
  write_text(dir / "permissions.xml", permissions_xml(a.run, g));
  for (const char* doc : {"governance", "permissions"}) {
    const std::string d = doc;
    openssl(dir, {"smime", "-sign", "-in", d + ".xml", "-text", "-out", d + ".p7s", "-signer", "ca.pem", "-inkey",
                  "ca.key"});
  }
  const auto shares = a.hosts.empty() ? std::vector<HostShare>{} : host_shares(a.hosts, a.actors);
  write_host_folders(dir, shares);
  ::umask(old_mask);
  std::printf(
      "DDS Security for run %s in %s: CA ca.pem (its key ca.key: keep it off the run's hosts), "
      "%zu identities (replay, learner, monitor, actor-0..%d), governance.p7s, permissions.p7s.\n",
      a.run.c_str(), dir.c_str(), g.size(), a.actors - 1);
  if (shares.empty()) {
    std::printf("Train with: --set dds.security.enabled=true --set dds.security.dir=%s\n", dir.c_str());
    return 0;
  }
  std::printf(
      "Per host, copy %s/hosts/HOST/ to that host's dds.security.dir (docs/cluster.md) and start there, "
      "with --set dds.security.enabled=true --set dds.security.dir=THAT_DIR:\n",
      dir.c_str());
  for (const HostShare& share : shares) {
    std::printf("  %s:", share.host.c_str());
    if (&share == &shares.front()) {  // the head
      std::printf(" tdaher replay --run %s --actors %d; tdaher learner --run %s --actors %d;", a.run.c_str(), a.actors,
                  a.run.c_str(), a.actors);
    }
    if (share.actors > 0) {
      std::printf(" tdaher actor --run %s --id %d --count %d", a.run.c_str(), share.first_actor, share.actors);
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

void add_security_command(CLI::App& app) {
  auto* security = app.add_subcommand("security", "DDS Security for a run: certificates and signed access rules");
  security->require_subcommand(1);
  auto a = std::make_shared<SecurityInit>();
  auto* init = security->add_subcommand(
      "init",
      "Create a run CA, one identity per node (replay, learner, monitor, actor-0..N-1) and the signed "
      "governance and permissions documents (only the learner writes weights, actors episodes, ...)");
  init->add_option("--run", a->run, "Run name (the topics the permissions name)")->required();
  init->add_option("--out", a->out, "Folder for the files (dds.security.dir); must not hold a CA yet")->required();
  init->add_option("--actors", a->actors, "Actor identities actor-0 .. actor-(N-1)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  init->add_option(
          "--hosts", a->hosts,
          "A multi-host run's hosts, the head (replay, learner) first, comma-separated: writes OUT/hosts/HOST/ "
          "with only the files and keys that host's nodes need, the actor workers split in ranges over the "
          "other hosts, and prints each host's commands")
      ->delimiter(',');
  init->callback([a] { run_security_init(*a); });
}

}  // namespace tdaher::app
