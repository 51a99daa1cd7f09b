// Vendor selection, option checks, topic names and QoS per topic kind; the rest is forwarded to
// the chosen backend (src/fastdds, src/cyclone).
#include "tdaher/dds/dds.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "backend.h"
#include "tdaher/paths/install_dir.h"

namespace tdaher::dds {

Vendor parse_vendor(std::string_view name) {
  if (name == "fastdds") return Vendor::kFastDds;
  if (name == "cyclonedds") return Vendor::kCycloneDds;
  throw Error("unknown DDS vendor '" + std::string(name) + "' (expected fastdds | cyclonedds)");
}

const char* vendor_name(Vendor vendor) { return vendor == Vendor::kFastDds ? "fastdds" : "cyclonedds"; }

std::string profile_path(const ParticipantOptions& options) {
  if (!options.profile.empty()) return options.profile;
  std::string dir = TDAHER_SOURCE_DDS_PROFILE_DIR;
  if (const char* env = std::getenv("TDAHER_DDS_PROFILES"); env && *env)
    dir = env;
  else if (std::string installed = paths::installed_data_dir("dds"); !installed.empty())
    dir = installed;
  return dir + "/" + vendor_name(options.vendor) + "_local.xml";
}

void check_run_name(std::string_view run) {
  const std::string quoted = "run name '" + std::string(run) + "'";
  if (run.empty()) throw Error("DDS participant needs a run name (the topic prefix)");
  if (run.size() > kMaxRunName) {
    throw Error(quoted + " is " + std::to_string(run.size()) + " characters long; at most " +
                std::to_string(kMaxRunName) + " fit in a DDS topic name");
  }
  for (char c : run) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!ok) throw Error(quoted + " may only hold letters, digits, '_', '-', '.' (it names the run's DDS topics)");
  }
}

std::string topic_prefix(std::string_view run) {
  check_run_name(run);
  std::string prefix;
  prefix.reserve(2 * run.size());
  if (run.front() >= '0' && run.front() <= '9') prefix += '/';
  for (char c : run) {
    if (c == '-') {
      prefix += "/h";
    } else if (c == '.') {
      prefix += "/p";
    } else {
      prefix += c;
    }
  }
  return prefix;
}

const char* node_state_name(NodeState state) {
  switch (state) {
    case NodeState::kStarting: return "starting";
    case NodeState::kRunning: return "running";
    case NodeState::kThrottling: return "throttling";
    case NodeState::kPaused: return "paused";
    case NodeState::kFinishing: return "finishing";
    case NodeState::kStopping: return "stopping";
  }
  return "invalid";
}

namespace detail {

QosSpec qos_for(Kind kind) {
  using ms = std::chrono::milliseconds;  // as messages.def writes its QoS
  switch (kind) {
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  case Kind::k##Type: return qos;
#include "tdaher/dds/messages.def"
    // clang-format on
  }
  throw Error("tdaher::dds: unknown message kind");
}

std::string make_topic_name(std::string_view run, Kind kind) {
  return topic_name(run, kMessages[static_cast<int>(kind)]);
}

bool Endpoint::wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const {
  // Polling keeps this vendor-neutral; it only runs at start-up.
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace detail

std::string topic_name(std::string_view run, const MessageInfo& message) {
  return topic_prefix(run) + "/" + message.topic_suffix;
}

namespace {

struct LocalAddress {
  std::string address, device;
  bool running = false;
};

// The IPv4 addresses of this host (of the network namespace the process runs in).
std::vector<LocalAddress> local_ipv4_addresses() {
  std::vector<LocalAddress> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* sin = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (inet_ntop(AF_INET, &sin->sin_addr, text, sizeof text) == nullptr) continue;
    out.push_back({text, i->ifa_name ? i->ifa_name : "?", (i->ifa_flags & IFF_RUNNING) != 0});
  }
  freeifaddrs(list);
  return out;
}

void check_options(const ParticipantOptions& options, const std::string& profile) {
  // 230: the highest domain id both vendors map to valid UDP ports (7400 + 250 * id + offsets).
  if (options.domain_id < 0 || options.domain_id > 230) {
    throw Error("DDS domain id " + std::to_string(options.domain_id) + " is out of range 0..230");
  }
  check_run_name(options.run);
  if (options.max_message_size != 0 && (options.max_message_size < 1024 || options.max_message_size > 65500)) {
    throw Error("DDS max message size " + std::to_string(options.max_message_size) +
                " is out of range 1024..65500 (0: the profile's)");
  }
  for (const std::string& peer : options.peers) {
    in_addr addr{};
    if (inet_pton(AF_INET, peer.c_str(), &addr) != 1) throw Error("DDS peer '" + peer + "' is not an IPv4 address");
  }
  if (!options.interfaces.empty()) {
    const std::vector<LocalAddress> local = local_ipv4_addresses();
    for (const std::string& address : options.interfaces) {
      in_addr addr{};
      if (inet_pton(AF_INET, address.c_str(), &addr) != 1) {
        throw Error("DDS interface '" + address + "' is not an IPv4 address");
      }
      // Fast DDS would start anyway, with no usable locator and one log line ("All whitelist
      // interfaces were filtered out"), and it skips interfaces that are not running: a veth
      // just set up takes up to a second to be.
      const auto it =
          std::find_if(local.begin(), local.end(), [&](const LocalAddress& a) { return a.address == address; });
      if (it == local.end()) {
        std::string list;
        for (const LocalAddress& a : local) list += (list.empty() ? "" : ", ") + a.address;
        throw Error("DDS interface '" + address + "' is not an address of this host (it has: " + list + ")");
      }
      if (!it->running) {
        throw Error("DDS interface '" + address + "' (" + it->device + ") is down or has no carrier yet");
      }
    }
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(profile, ec)) {
    throw Error(std::string(vendor_name(options.vendor)) + " profile '" + profile +
                "' is not a readable file (set ParticipantOptions::profile or $TDAHER_DDS_PROFILES)");
  }
}

}  // namespace

Participant::Participant(const ParticipantOptions& options) {
  const std::string profile = profile_path(options);
  check_options(options, profile);
  impl_ = options.vendor == Vendor::kFastDds ? detail::make_fastdds_participant(options, profile)
                                             : detail::make_cyclone_participant(options, profile);
}

Participant::~Participant() = default;
Participant::Participant(Participant&&) noexcept = default;
Participant& Participant::operator=(Participant&&) noexcept = default;

std::unique_ptr<detail::Endpoint> Participant::create(detail::Kind kind, bool is_writer) {
  if (!impl_) throw Error("tdaher::dds: use of a moved-from Participant");
  return impl_->create(kind, is_writer);
}

Vendor Participant::vendor() const { return impl_->options().vendor; }
int Participant::domain_id() const { return impl_->options().domain_id; }
const std::string& Participant::run() const { return impl_->options().run; }

}  // namespace tdaher::dds
