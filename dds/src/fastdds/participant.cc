// Fast DDS 2.9 backend: a DomainParticipant built from the XML profile "tdaher", one publisher
// and one subscriber, and typed endpoints that convert to and from the fastddsgen classes.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "backend.h"
#include "fastdds/convert.h"

namespace tdaher::dds::fastdds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using eprosima::fastrtps::types::ReturnCode_t;

// The participant profile every tdaher process loads from the profiles file.
constexpr const char* kProfileName = "tdaher";

bool ok(const ReturnCode_t& rc) { return rc == ReturnCode_t::RETCODE_OK; }

Duration_t to_duration(std::chrono::nanoseconds d) {
  if (d.count() <= 0) return Duration_t(0, 0);
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(d);
  return Duration_t(static_cast<int32_t>(s.count()), static_cast<uint32_t>((d - s).count()));
}

// Reliability, durability, history and resource limits shared by DataWriterQos/DataReaderQos.
template <class Qos> void apply(const detail::QosSpec& spec, Qos& q) {
  q.reliability().kind = spec.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = to_duration(spec.max_blocking);
  q.durability().kind = spec.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = spec.keep_all ? fdds::KEEP_ALL_HISTORY_QOS : fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = spec.depth;
  q.resource_limits().max_samples = spec.depth;
  q.resource_limits().max_instances = 1;  // unkeyed topics
  q.resource_limits().max_samples_per_instance = spec.depth;
  q.resource_limits().allocated_samples = std::min(spec.depth, 16);
  if (spec.liveliness_lease.count() > 0) {
    q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = to_duration(spec.liveliness_lease);
  }
  // Unbounded sequences: the preallocated payloads (sized for 100 elements) must grow.
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
}

// Fast DDS keeps XML profiles process-wide by name: a second file defining "tdaher" is refused
// with only a log line, and the first file's profile would silently be used. So one process uses
// one profiles file, and asking for another is an error.
void load_profiles_once(const std::string& profile, const std::string& context) {
  static std::mutex mu;
  static std::string loaded;
  std::error_code ec;
  const std::string path = std::filesystem::weakly_canonical(profile, ec).string();
  std::lock_guard lock(mu);
  if (loaded == path) return;
  if (!loaded.empty()) {
    throw Error("Fast DDS: this process already uses profiles file '" + loaded +
                "'; Fast DDS keeps profiles by name process-wide, so it cannot also use another" + context);
  }
  if (!ok(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path))) {
    throw Error("Fast DDS: cannot load the XML profiles file" + context);
  }
  loaded = path;
}

// What deploy/dds/fastdds_local.xml sets (numbers in its comment); used when the transports are
// built here rather than taken from the profile.
constexpr std::uint32_t kSocketBuffer = 4u << 20;
constexpr std::uint32_t kShmSegment = 8u << 20;
constexpr std::uint32_t kShmPortQueue = 1024;
constexpr std::uint32_t kPeersRange = 32;  // participant ids probed per initial peer

std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> make_udp(
    const std::vector<std::string>& interfaces) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->sendBufferSize = kSocketBuffer;
  udp->receiveBufferSize = kSocketBuffer;
  udp->maxInitialPeersRange = kPeersRange;
  udp->interfaceWhiteList = interfaces;
  return udp;
}

void add_peer(eprosima::fastrtps::rtps::LocatorList_t& list, const std::string& address) {
  eprosima::fastrtps::rtps::Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, address);  // checked to be IPv4 in dds.cc
  list.push_back(loc);
}

// ParticipantOptions' interfaces, udp_only and peers applied to the profile's participant QoS.
// The builtin security plugins' properties (Fast DDS 2.9's documented dds.sec.* names).
void apply_security(const ParticipantOptions::Security& sec, fdds::DomainParticipantQos& qos) {
  if (!sec.enabled()) return;
  auto& props = qos.properties().properties();
  const auto set = [&](const std::string& name, const std::string& value) { props.emplace_back(name, value); };
  const std::string pki = "dds.sec.auth.builtin.PKI-DH.", ac = "dds.sec.access.builtin.Access-Permissions.";
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set(pki + "identity_ca", "file://" + sec.ca);
  set(pki + "identity_certificate", "file://" + sec.certificate);
  set(pki + "private_key", "file://" + sec.private_key);
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set(ac + "permissions_ca", "file://" + sec.ca);
  set(ac + "governance", "file://" + sec.governance);
  set(ac + "permissions", "file://" + sec.permissions);
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

void apply_network_options(const ParticipantOptions& options, fdds::DomainParticipantQos& qos,
                           const std::string& context) {
  namespace rtps = eprosima::fastdds::rtps;
  auto& transport = qos.transport();
  auto& peers = qos.wire_protocol().builtin.initialPeersList;
  if (!options.interfaces.empty()) {
    // The profile's transports and peers are loopback ones; these replace them.
    transport.user_transports.clear();
    if (!options.udp_only) {
      auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
      shm->segment_size(kShmSegment);
      shm->port_queue_capacity(kShmPortQueue);
      transport.user_transports.push_back(shm);
    }
    transport.user_transports.push_back(make_udp(options.interfaces));
    transport.use_builtin_transports = false;
    peers.clear();
    for (const std::string& address : options.interfaces) add_peer(peers, address);  // this host's other processes
  } else if (options.udp_only) {
    // The profile's transports without shared memory, so its UDP interface allow-list stays.
    auto& t = transport.user_transports;
    t.erase(std::remove_if(t.begin(), t.end(),
                           [](const auto& d) {
                             return std::dynamic_pointer_cast<rtps::SharedMemTransportDescriptor>(d) != nullptr;
                           }),
            t.end());
    if (transport.use_builtin_transports) {  // builtin = SHM + UDPv4 on every interface
      transport.use_builtin_transports = false;
      t.push_back(make_udp({}));
    }
    if (t.empty()) throw Error("Fast DDS: udp only, but the profile has no transport besides shared memory" + context);
  }
  for (const std::string& peer : options.peers) add_peer(peers, peer);
  if (options.max_message_size != 0) {
    if (options.security.enabled()) {  // measured: no sample flows, at 1472 or 8972
      throw Error("Fast DDS: max message size " + std::to_string(options.max_message_size) +
                  " with DDS Security: the security handshake's messages (certificates, permissions) are not "
                  "fragmented and do not fit, so no node would authenticate; leave it 0 or use Cyclone DDS" +
                  context);
    }
    if (transport.use_builtin_transports) {
      throw Error("Fast DDS: max message size " + std::to_string(options.max_message_size) +
                  " needs a profile with its own transports (this one uses the builtin ones)" + context);
    }
    int udp_transports = 0;
    for (auto& d : transport.user_transports) {
      if (auto udp = std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(d)) {
        // A copy: the profile's descriptors are shared with every later participant of the process.
        auto sized = std::make_shared<rtps::UDPv4TransportDescriptor>(*udp);
        sized->maxMessageSize = options.max_message_size;
        d = sized;
        ++udp_transports;
      }
    }
    if (udp_transports == 0) {
      throw Error("Fast DDS: max message size " + std::to_string(options.max_message_size) +
                  " set, but the profile has no UDPv4 transport" + context);
    }
  }
}

class FastParticipant;

// PolicyWeights as a bounded type: at most `max_params` floats. Fast DDS uses data-sharing only for
// bounded types, and sizes the writer's shared pool (and the readers' preallocated payloads) by
// m_typeSize. The generated class is unbounded (the IDL's sequences are), so this declares the bound
// that ParticipantOptions::policy_weights_floats gives; the wire format is unchanged.
class BoundedPolicyWeightsType final : public ::tdaher::PolicyWeightsPubSubType {
 public:
  explicit BoundedPolicyWeightsType(std::uint32_t max_params) {
    // XCDR1 after the 4-byte encapsulation: run (4 + up to kMaxRunName + 1, padded to 8 for run_id)
    // 112, run_id 8, version 4, params' length 4, then the floats; 8 more for submessage alignment.
    m_typeSize = 4 + 128 + 4 * max_params + 8;
  }
  bool is_bounded() const override { return true; }
};

// Whether M's topic goes by data-sharing: the weights, when the participant knows their size
// (ParticipantOptions::policy_weights_floats) and neither udp_only nor security rules it out.
template <class M> bool shared_topic(const ParticipantOptions& o) {
  return std::is_same_v<M, PolicyWeights> && o.policy_weights_floats > 0 &&
         o.policy_weights_floats <= kMaxSharedWeights && !o.udp_only && !o.security.enabled();
}

// DataWriterQos/DataReaderQos: data-sharing with the endpoints on this host (others go by the
// transports), or none.
template <class Qos> void apply_data_sharing(bool shared, Qos& q) {
  if (shared) {
    q.data_sharing().automatic();
  } else {
    q.data_sharing().off();
  }
}

template <class M> class FastWriter final : public detail::Endpoint {
 public:
  FastWriter(std::shared_ptr<FastParticipant> owner, fdds::Publisher* pub, fdds::DataWriter* w, std::string topic,
             std::uint32_t max_params, std::chrono::milliseconds liveliness_lease)
      : owner_(std::move(owner)), pub_(pub), writer_(w), topic_(std::move(topic)), max_params_(max_params) {
    if (liveliness_lease.count() > 0) {
      asserter_.emplace(liveliness_lease, [w] { w->assert_liveliness(); });
    }
  }
  ~FastWriter() override {
    asserter_.reset();
    pub_->delete_datawriter(writer_);
  }

  const std::string& topic() const override { return topic_; }
  std::size_t matched() const override {
    fdds::PublicationMatchedStatus st;
    return ok(writer_->get_publication_matched_status(st)) ? static_cast<std::size_t>(st.current_count) : 0;
  }
  bool write(const void* sample) override {
    if constexpr (std::is_same_v<M, PolicyWeights>) {
      const std::size_t n = static_cast<const M*>(sample)->params.size();
      if (max_params_ > 0 && n > max_params_) {  // it would not fit the shared pool's slots
        throw Error("Fast DDS: PolicyWeights of " + std::to_string(n) + " params on '" + topic_ +
                    "', but this participant was made for at most " + std::to_string(max_params_) +
                    " (ParticipantOptions::policy_weights_floats)");
      }
    }
    std::lock_guard lock(mu_);
    to_wire(*static_cast<const M*>(sample), wire_);
    return writer_->write(&wire_);  // false on a full history after max_blocking_time, or error
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return ok(writer_->wait_for_acknowledgments(to_duration(timeout)));
  }
  bool take(void*, std::chrono::milliseconds, WriterId*) override { throw Error("take() on a writer"); }
  bool writer_alive(WriterId) const override { throw Error("writer_alive() on a writer"); }
  void on_data_available(std::function<void()>) override { throw Error("listener on a writer"); }

 private:
  std::shared_ptr<FastParticipant> owner_;
  fdds::Publisher* pub_;
  fdds::DataWriter* writer_;
  std::string topic_;
  const std::uint32_t max_params_;  // PolicyWeights by data-sharing: its bound; else 0
  std::mutex mu_;
  typename WireOf<M>::type wire_;                       // reused so steady-state writes do not allocate
  std::optional<detail::LivelinessAsserter> asserter_;  // with a liveliness lease (qos_for)
};

WriterId writer_id(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the writer's 16-byte GUID
  for (std::size_t i = 0; i < 16; ++i) h = (h ^ handle.value[i]) * 1099511628211ull;
  return h;
}

// The reader's data callback, the writers it matches (Fast DDS 2.9's
// DataReader::get_matched_publications is unsupported, so they are counted here) and those of
// them whose liveliness lapsed. The mutex is held while the callback runs: callbacks of one
// reader never overlap, and set() returns only once a running callback has finished (so
// clearing it is a barrier).
class Listener final : public fdds::DataReaderListener {
 public:
  void set(std::function<void()> fn) {
    std::lock_guard lock(mu_);
    fn_ = std::move(fn);
  }
  void on_data_available(fdds::DataReader*) override {
    std::lock_guard lock(mu_);
    if (fn_) fn_();
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& st) override {
    std::lock_guard lock(writers_mu_);
    const WriterId id = writer_id(st.last_publication_handle);
    if (st.current_count_change > 0) writers_.insert(id);
    if (st.current_count_change < 0) {
      writers_.erase(id);
      not_alive_.erase(id);
    }
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& st) override {
    std::lock_guard lock(writers_mu_);
    const WriterId id = writer_id(st.last_publication_handle);
    if (st.not_alive_count_change > 0) not_alive_.insert(id);
    if (st.not_alive_count_change < 0 || st.alive_count_change > 0) not_alive_.erase(id);
  }
  bool alive(WriterId id) const {
    std::lock_guard lock(writers_mu_);
    return writers_.count(id) > 0 && not_alive_.count(id) == 0;
  }

 private:
  std::mutex mu_;
  std::function<void()> fn_;
  mutable std::mutex writers_mu_;  // apart from mu_: a data callback may ask
  std::set<WriterId> writers_;
  std::set<WriterId> not_alive_;  // matched writers whose liveliness lease lapsed
};

template <class M> class FastReader final : public detail::Endpoint {
 public:
  FastReader(std::shared_ptr<FastParticipant> owner, fdds::Subscriber* sub, fdds::DataReader* r,
             std::unique_ptr<Listener> listener, std::string topic)
      : owner_(std::move(owner)), sub_(sub), reader_(r), listener_(std::move(listener)), topic_(std::move(topic)) {}
  ~FastReader() override {
    listener_->set(nullptr);  // waits for a running callback
    reader_->set_listener(nullptr);
    sub_->delete_datareader(reader_);
  }

  const std::string& topic() const override { return topic_; }
  std::size_t matched() const override {
    fdds::SubscriptionMatchedStatus st;
    return ok(reader_->get_subscription_matched_status(st)) ? static_cast<std::size_t>(st.current_count) : 0;
  }
  bool write(const void*) override { throw Error("write() on a reader"); }
  bool wait_for_acks(std::chrono::milliseconds) override { throw Error("wait_for_acks() on a reader"); }

  bool writer_alive(WriterId writer) const override { return listener_->alive(writer); }

  bool take(void* out, std::chrono::milliseconds timeout, WriterId* from) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      {
        std::lock_guard lock(mu_);
        fdds::SampleInfo info;
        const ReturnCode_t rc = reader_->take_next_sample(&wire_, &info);
        if (ok(rc)) {
          if (!info.valid_data) continue;  // a writer's unregister/dispose notice
          from_wire(wire_, *static_cast<M*>(out));
          if (from != nullptr) *from = writer_id(info.publication_handle);
          return true;
        }
        if (rc != ReturnCode_t::RETCODE_NO_DATA) {
          throw Error("Fast DDS: take on '" + topic_ + "' failed (ReturnCode " + std::to_string(rc()) + ")");
        }
      }
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::nanoseconds::zero()) return false;
      reader_->wait_for_unread_message(to_duration(left));
    }
  }
  void on_data_available(std::function<void()> callback) override { listener_->set(std::move(callback)); }

 private:
  std::shared_ptr<FastParticipant> owner_;
  fdds::Subscriber* sub_;
  fdds::DataReader* reader_;
  std::unique_ptr<Listener> listener_;  // outlives reader_ (deleted in the destructor body)
  std::string topic_;
  std::mutex mu_;
  typename WireOf<M>::type wire_;  // receives; its buffers rotate with the caller's
};

class FastParticipant final : public detail::ParticipantImpl {
 public:
  FastParticipant(const ParticipantOptions& options, const std::string& profile) : ParticipantImpl(options) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    const std::string context = " (domain " + std::to_string(options.domain_id) + ", profile '" + profile + "')";
    load_profiles_once(profile, context);
    fdds::DomainParticipantQos qos;
    if (!ok(factory->get_participant_qos_from_profile(kProfileName, qos))) {
      throw Error(std::string("Fast DDS: no participant profile '") + kProfileName + "' in the file" + context);
    }
    apply_network_options(options, qos, context);
    apply_security(options.security, qos);
    qos.name("tdaher/" + options.run);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos);
    if (participant_ == nullptr) throw Error("Fast DDS: cannot create a participant" + context + "; see the log above");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      cleanup();
      throw Error("Fast DDS: cannot create a publisher/subscriber" + context);
    }
  }
  ~FastParticipant() override { cleanup(); }

 private:
  // Topics (and their types) are created once per participant: Fast DDS refuses a second
  // create_topic with the same name. Defined before create(): clang 14 does not instantiate a
  // member template that a generic lambda calls before its definition (an undefined symbol).
  template <class M> fdds::Topic* topic_for(detail::Kind kind) {
    std::lock_guard lock(mu_);
    const std::string name = detail::make_topic_name(options().run, kind);
    if (auto it = topics_.find(name); it != topics_.end()) return it->second;
    fdds::TypeSupport type(shared_topic<M>(options())
                               ? new BoundedPolicyWeightsType(options().policy_weights_floats)
                               : static_cast<fdds::TopicDataType*>(new typename WireOf<M>::pubsub()));
    if (!ok(type.register_type(participant_)))
      throw Error("Fast DDS: cannot register type " + type.get_type_name() + where());
    fdds::Topic* topic = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw Error("Fast DDS: cannot create topic '" + name + "'" + where());
    topics_.emplace(name, topic);
    return topic;
  }

 public:
  std::unique_ptr<detail::Endpoint> create(detail::Kind kind, bool is_writer) override {
    return detail::dispatch(kind, [&](auto tag) -> std::unique_ptr<detail::Endpoint> {
      using M = typename decltype(tag)::type;
      fdds::Topic* topic = topic_for<M>(kind);
      const detail::QosSpec spec = detail::qos_for(kind);
      auto self = std::static_pointer_cast<FastParticipant>(shared_from_this());
      const bool shared = shared_topic<M>(options());
      if (is_writer) {
        fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
        apply(spec, q);
        apply_data_sharing(shared, q);
        // The pool's slots: keep-last 1 plus 3, so that a reader still deserialising a version is
        // not overwritten before 3 newer ones were written.
        if (shared) q.resource_limits().extra_samples = 3;
        // 100 ms instead of 3 s: a fragment lost toward a Cyclone reader is repaired on the next
        // heartbeat (Fast DDS's default heartbeat period is 3 s).
        q.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, 100'000'000);
        q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
        fdds::DataWriter* w = publisher_->create_datawriter(topic, q);
        if (w == nullptr) throw Error("Fast DDS: cannot create a writer on '" + topic->get_name() + "'" + where());
        return std::make_unique<FastWriter<M>>(self, publisher_, w, topic->get_name(),
                                               shared ? options().policy_weights_floats : 0, spec.liveliness_lease);
      }
      fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
      apply(spec, q);
      apply_data_sharing(shared, q);
      auto listener = std::make_unique<Listener>();
      fdds::DataReader* r =
          subscriber_->create_datareader(topic, q, listener.get(),
                                         fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched()
                                                                            << fdds::StatusMask::liveliness_changed());
      if (r == nullptr) throw Error("Fast DDS: cannot create a reader on '" + topic->get_name() + "'" + where());
      return std::make_unique<FastReader<M>>(self, subscriber_, r, std::move(listener), topic->get_name());
    });
  }

 private:
  std::string where() const { return " (domain " + std::to_string(options().domain_id) + ")"; }

  void cleanup() {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mu_;
  std::map<std::string, fdds::Topic*> topics_;
};

}  // namespace
}  // namespace tdaher::dds::fastdds

namespace tdaher::dds::detail {

std::shared_ptr<ParticipantImpl> make_fastdds_participant(const ParticipantOptions& options,
                                                          const std::string& profile) {
  return std::make_shared<fastdds::FastParticipant>(options, profile);
}

}  // namespace tdaher::dds::detail
