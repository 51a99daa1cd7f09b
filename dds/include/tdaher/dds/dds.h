// The vendor-neutral DDS interface of TDAHER: plain message structs (messages.def, the one list
// of the wire contract: idl/tdaher.idl's types with their topics, QoS and roles), a Participant on
// one domain, and typed Writer<T> / Reader<T> whose QoS is fixed per message (messages.def). The vendor (Fast DDS or Cyclone DDS) is chosen at run time; no vendor header is
// visible here. Setup failures throw tdaher::dds::Error with a message naming what failed.
//
// Lifetime: writers and readers keep their participant's DDS entities alive, so they may
// outlive the Participant object. Writer, Reader and Participant methods are thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace tdaher::dds {

// The liveliness lease of a PolicyWeights writer (manual by topic, asserted by a thread of its
// own): a reader sees the writer of a crashed or stopped process not alive this long after.
inline constexpr std::chrono::milliseconds kWeightsLivelinessLease{2000};
// The same lease on the control topics each node binds to its sender (nodes/sender_binding.h):
// batches, batch requests, flow control and eval results.
inline constexpr std::chrono::milliseconds kControlLivelinessLease{2000};

// ---- Messages: declared once, in messages.def (topic, QoS, roles, fields: the IDL's field for field)

// The IDL's enums; a received value outside them is the sender's fault (check before use).
enum class BatchKind : std::uint32_t { kTraining = 0, kNormalizer = 1 };
enum class NodeState : std::uint32_t { kStarting = 0, kRunning, kThrottling, kPaused, kFinishing, kStopping };
// "starting", "running", "throttling", "paused", "finishing", "stopping"; "invalid" outside them.
const char* node_state_name(NodeState state);
// Whether a received state is one of the IDL's. Fast DDS's generated code hands any 32-bit value
// through (the taker checks it: a BatchKind by nodes::batch_fits); Cyclone DDS's decoder drops
// such a sample uncounted.
constexpr bool known(NodeState s) {
  return static_cast<std::uint32_t>(s) <= static_cast<std::uint32_t>(NodeState::kStopping);
}

// The roles of a run's participants, as messages.def says who writes and reads each topic.
enum class Role : unsigned { kActor = 1, kReplay = 2, kLearner = 4, kMonitor = 8 };
constexpr Role operator|(Role a, Role b) {
  return static_cast<Role>(static_cast<unsigned>(a) | static_cast<unsigned>(b));
}
constexpr bool has(Role set, Role role) { return (static_cast<unsigned>(set) & static_cast<unsigned>(role)) != 0; }

// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) struct Type {
#define TDAHER_FIELD(type, name, init) type name{init};
#define TDAHER_END(Type) \
  bool operator==(const Type&) const = default; \
  };
#include "tdaher/dds/messages.def"
// clang-format on

// One message of the table, for code that goes over all of them (the security permissions).
struct MessageInfo {
  const char* type;          // "Episode", as in the IDL
  const char* topic_suffix;  // "episodes": the topic is "<topic_prefix(run)>/<suffix>"
  Role writers, readers;     // who may write and read it
};
inline constexpr MessageInfo kMessages[] = {
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) {#Type, suffix, writers, readers},
#include "tdaher/dds/messages.def"
    // clang-format on
};

// ---- Errors, vendors, options

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Vendor { kFastDds, kCycloneDds };

// "fastdds" | "cyclonedds" (the config's dds.vendor); throws Error naming the bad value.
Vendor parse_vendor(std::string_view name);
const char* vendor_name(Vendor vendor);

struct ParticipantOptions {
  Vendor vendor = Vendor::kFastDds;
  int domain_id = 0;  // 0..230; runs and concurrent tests are separated by domain id
  std::string run;    // the run name (check_run_name); its topic_prefix starts every topic name
  // Vendor XML profile (Fast DDS profiles file / Cyclone config file). Empty: the loopback-only
  // profile <vendor>_local.xml from $TDAHER_DDS_PROFILES, else PREFIX/share/tdaher/dds of an
  // installed binary if it exists, else the source tree's deploy/dds.
  // One process uses one Fast DDS profiles file, and one Cyclone config per domain id.
  std::string profile;
  // Multi-host runs (docs/cluster.md). All three empty/false: the profile alone decides.
  //
  // Unicast discovery peers (IPv4 addresses): the other hosts. Added to the profile's peers, or,
  // with `interfaces` set, replacing them (the profile's are loopback), plus the own interfaces
  // so that the processes on one host still find each other.
  std::vector<std::string> peers;
  // Local IPv4 addresses DDS may use, each an address of this host. Empty: the profile's
  // interfaces. Fast DDS then uses tdaher's UDPv4 transport restricted to these (and its shared
  // memory unless udp_only) instead of the profile's transports; Cyclone uses these instead of the
  // profile's <Interfaces> and keeps the rest of the profile (AllowMulticast included).
  std::vector<std::string> interfaces;
  // No shared memory, UDP only: for processes that share /dev/shm but not a network (network
  // namespaces; Fast DDS would otherwise discover and talk over /dev/shm), and so that a one-host
  // test exercises the path a cross-host run takes.
  bool udp_only = false;
  // The largest UDP datagram DDS sends, in bytes; 0: the profile's (64 KB in deploy/dds, which the
  // kernel splits into IP fragments: a frame lost on the way loses the whole datagram, ~44 frames,
  // and the reliable protocol resends it). At or below the path MTU less 28 (1472 on Ethernet)
  // every datagram is one frame and a loss costs one RTPS fragment. 1024..65500. Fast DDS applies
  // it to its UDP transports (and, since a participant fragments for its smallest transport, to
  // shared memory too); Cyclone to General/MaxMessageSize, with fragments 128 bytes smaller.
  std::uint32_t max_message_size = 0;
  // The PolicyWeights params every weights sample of this participant carries at most (the
  // run's Policy::num_parameters); 0: not known. With Fast DDS, a known size up to
  // kMaxSharedWeights makes the weights topic's type bounded, so that Fast DDS hands the weights
  // to readers on the same host by data-sharing: they deserialise straight from the writer's
  // shared-memory pool, with no transport copy and no 64 KB fragments (1 MiB to 8 processes in
  // about half the time, docs/results/scaling.md). Not with udp_only (it stands for other hosts)
  // nor with security (data-sharing would bypass its encryption). A writer then refuses a larger
  // sample (Error); readers take any size from writers that do not share. Cyclone DDS ignores it.
  std::uint32_t policy_weights_floats = 0;
  // DDS Security with the vendors' builtin plugins (authentication PKI-DH, access control by
  // signed governance and permissions, AES-GCM-GMAC): the participant proves `certificate`
  // (signed by `ca`), and may only read and write what `permissions` grants its subject. Absolute
  // paths (tdaher security init writes them); all empty: no security.
  struct Security {
    std::string ca;           // identity and permissions CA certificate (PEM)
    std::string certificate;  // this participant's identity certificate (PEM)
    std::string private_key;  // its key (PEM)
    std::string governance;   // S/MIME-signed governance document
    std::string permissions;  // S/MIME-signed permissions document
    bool enabled() const { return !ca.empty(); }
  } security;
};

// The profile file used for `options` (resolves the empty default).
std::string profile_path(const ParticipantOptions& options);

// Removes the Fast DDS shared-memory files in /dev/shm that dead processes left (a SIGKILLed
// process cleans nothing): files whose owner's lock is free, and, with domain_id >= 0, that
// domain's unlocked port files, and data-sharing pools that no live process maps. Live
// participants' files are locked (or mapped) and stay. Call it after the
// processes of a run on `domain_id` have stopped (shm_cleanup.cc says how files are recognised).
void remove_leftover_shm(int domain_id = -1);

// A writer as a reader knows it: the vendor's handle of the remote DataWriter (Fast DDS: its
// GUID, folded to 64 bits; Cyclone: its instance handle). Stable while that writer lives; a
// restarted process's writer is another one.
using WriterId = std::uint64_t;

namespace detail {

// One value per message of messages.def, in its order.
enum class Kind {
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) k##Type,
#include "tdaher/dds/messages.def"
  // clang-format on
};
template <class T> struct KindOf;
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  template <> struct KindOf<Type> { static constexpr Kind value = Kind::k##Type; };
#include "tdaher/dds/messages.def"
// clang-format on

// One vendor DataWriter or DataReader. Samples cross as pointers to the message struct of the
// endpoint's Kind; Writer<T>/Reader<T> guarantee the match.
class Endpoint {
 public:
  virtual ~Endpoint() = default;
  virtual const std::string& topic() const = 0;
  virtual std::size_t matched() const = 0;
  virtual bool write(const void* sample) = 0;                         // writers only
  virtual bool wait_for_acks(std::chrono::milliseconds timeout) = 0;  // writers only
  // Readers only. `from` (may be null) gets the sample's writer.
  virtual bool take(void* sample, std::chrono::milliseconds timeout, WriterId* from) = 0;
  virtual bool writer_alive(WriterId writer) const = 0;                // readers only
  virtual void on_data_available(std::function<void()> callback) = 0;  // readers only
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const;
};

class ParticipantImpl;

}  // namespace detail

// Publishes T on the participant's "<run>/<topic>" with the topic kind's QoS.
template <class T> class Writer {
 public:
  // False when the sample was not queued: the history stayed full (readers not keeping up) for
  // the topic's max blocking time, or the vendor refused it.
  [[nodiscard]] bool write(const T& sample) { return ep_->write(&sample); }
  std::size_t matched() const { return ep_->matched(); }
  // Gate publishing on this, not on a sleep: discovery takes 5 ms to 3 s (loopback, both vendors).
  [[nodiscard]] bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const {
    return ep_->wait_for_matched(n, timeout);
  }
  // True when every matched reliable reader acknowledged every sample written so far.
  [[nodiscard]] bool wait_for_acks(std::chrono::milliseconds timeout) { return ep_->wait_for_acks(timeout); }
  const std::string& topic() const { return ep_->topic(); }

 private:
  friend class Participant;
  explicit Writer(std::unique_ptr<detail::Endpoint> ep) : ep_(std::move(ep)) {}
  std::unique_ptr<detail::Endpoint> ep_;
};

// Receives T from "<run>/<topic>", by polling take() or from a listener.
template <class T> class Reader {
 public:
  // Waits up to `timeout` (0: no wait) for a sample and moves it into `out`, reusing out's
  // buffers where the vendor allows. False on timeout.
  [[nodiscard]] bool take(T& out, std::chrono::milliseconds timeout) { return ep_->take(&out, timeout, nullptr); }
  // The same, saying which writer sent it.
  [[nodiscard]] bool take(T& out, std::chrono::milliseconds timeout, WriterId& from) {
    return ep_->take(&out, timeout, &from);
  }
  std::optional<T> take(std::chrono::milliseconds timeout) {
    T out;
    if (!ep_->take(&out, timeout, nullptr)) return std::nullopt;
    return out;
  }
  // Whether `writer` (from take) is still there: matched and alive. False once it is deleted or
  // its participant's lease expired, and while its own liveliness lease has lapsed (its process
  // crashed or stopped: about 2 s on the weights topic); true again if it reasserts liveliness.
  bool writer_alive(WriterId writer) const { return ep_->writer_alive(writer); }
  std::size_t matched() const { return ep_->matched(); }
  [[nodiscard]] bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const {
    return ep_->wait_for_matched(n, timeout);
  }
  // Calls `callback` on a DDS thread when new samples arrive (empty function: stop). It should
  // drain with take(out, 0ms) and return quickly. Samples queued before the call do not trigger
  // it: drain once after registering. Callbacks of one reader never overlap; this returns after
  // a running callback has finished, so clearing it is a barrier. Not callable from a callback.
  void on_data_available(std::function<void()> callback) { ep_->on_data_available(std::move(callback)); }
  const std::string& topic() const { return ep_->topic(); }

 private:
  friend class Participant;
  explicit Reader(std::unique_ptr<detail::Endpoint> ep) : ep_(std::move(ep)) {}
  std::unique_ptr<detail::Endpoint> ep_;
};

// One DDS domain participant of the chosen vendor.
class Participant {
 public:
  // Throws Error (unknown profile file, bad run name or domain, vendor failure naming the domain).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(Participant&&) noexcept;  // a moved-from Participant may only be destroyed or assigned
  Participant& operator=(Participant&&) noexcept;

  template <class T> Writer<T> writer() { return Writer<T>(create(detail::KindOf<T>::value, true)); }
  template <class T> Reader<T> reader() { return Reader<T>(create(detail::KindOf<T>::value, false)); }

  Vendor vendor() const;
  int domain_id() const;
  const std::string& run() const;

 private:
  std::unique_ptr<detail::Endpoint> create(detail::Kind kind, bool is_writer);
  std::shared_ptr<detail::ParticipantImpl> impl_;
};

// The largest ParticipantOptions::policy_weights_floats that turns on data-sharing (64 MiB of
// floats: the writer's pool holds two samples in /dev/shm). Larger nets go by the transports.
constexpr std::uint32_t kMaxSharedWeights = 16u << 20;

// A run name is 1 to kMaxRunName letters, digits, '_', '-' and '.'. Throws Error saying why a
// name is not one (before any process of a run starts, so that no node fails on it later).
constexpr std::size_t kMaxRunName = 100;
void check_run_name(std::string_view run);

// The run's topic prefix, the same with either vendor so that their nodes meet. Cyclone DDS 0.10
// takes only [A-Za-z_/][A-Za-z0-9_/]* as a topic name (Fast DDS takes any), so every character a
// run name may hold but Cyclone refuses is written as '/' and a letter, '/' being the one
// character a topic may hold and a run name may not: '-' -> "/h", '.' -> "/p", and a leading digit
// d -> "/d" (e.g. "FetchReach-seed0" -> "FetchReach/hseed0", "2024.run" -> "/2024/prun"). Letters,
// digits and '_' stay, so distinct run names give distinct prefixes. Throws as check_run_name.
std::string topic_prefix(std::string_view run);

// "<topic_prefix(run)>/<suffix>" with the message's topic suffix in messages.def ("episodes",
// "weights", ...): the names other DDS tools subscribe to.
std::string topic_name(std::string_view run, const MessageInfo& message);
template <class T> std::string topic_name(std::string_view run) {
  return topic_name(run, kMessages[static_cast<int>(detail::KindOf<T>::value)]);
}

}  // namespace tdaher::dds
