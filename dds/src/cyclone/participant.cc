// Cyclone DDS 0.10 backend (C API; Debian 12 has no cyclonedds-cxx): a domain configured from the
// XML profile, one participant, and typed endpoints over the idlc-generated C structs.
#include <dds/dds.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "backend.h"
#include "cyclone/convert.h"

namespace tdaher::dds::cyclone {
namespace {

std::string rc_text(dds_return_t rc) { return std::string(dds_strretcode(rc)) + " (" + std::to_string(rc) + ")"; }

dds_duration_t to_duration(std::chrono::nanoseconds d) { return d.count() > 0 ? d.count() : 0; }

// Cyclone configures a whole domain, once per process: the first participant on a domain id
// creates it from the config string, later ones share it (and must ask for the same config),
// the last one deletes it. Deleting a domain would delete every participant in it.
class DomainRegistry {
 public:
  static DomainRegistry& instance() {
    static DomainRegistry registry;
    return registry;
  }
  void acquire(dds_domainid_t id, const std::string& config) {
    std::lock_guard lock(mu_);
    auto it = domains_.find(id);
    if (it != domains_.end()) {
      if (it->second.config != config) {
        throw Error("Cyclone DDS: domain " + std::to_string(id) + " already exists in this process with config '" +
                    it->second.config + "', not '" + config + "'");
      }
      ++it->second.refs;
      return;
    }
    const dds_entity_t domain = dds_create_domain(id, config.c_str());
    if (domain < 0) {
      throw Error("Cyclone DDS: cannot create domain " + std::to_string(id) + " with config '" + config +
                  "': " + rc_text(domain));
    }
    domains_.emplace(id, Entry{domain, config, 1});
  }
  void release(dds_domainid_t id) {
    std::lock_guard lock(mu_);
    auto it = domains_.find(id);
    if (it == domains_.end() || --it->second.refs > 0) return;
    dds_delete(it->second.handle);
    domains_.erase(it);
  }

 private:
  struct Entry {
    dds_entity_t handle;
    std::string config;
    int refs;
  };
  std::mutex mu_;
  std::map<dds_domainid_t, Entry> domains_;
};

// Cyclone's reliability/durability/history/resource-limit/liveliness QoS for one topic kind.
struct Qos {
  explicit Qos(const detail::QosSpec& spec) : q(dds_create_qos()) {
    if (q == nullptr) throw Error("Cyclone DDS: out of memory creating a QoS");
    dds_qset_reliability(q, spec.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                         to_duration(spec.max_blocking));
    dds_qset_durability(q, spec.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, spec.keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST, spec.depth);
    dds_qset_resource_limits(q, spec.depth, 1, spec.depth);
    if (spec.liveliness_lease.count() > 0) {
      dds_qset_liveliness(q, DDS_LIVELINESS_MANUAL_BY_TOPIC, to_duration(spec.liveliness_lease));
    }
  }
  ~Qos() { dds_delete_qos(q); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* q;
};

// Removes every `<tag ...>...</tag>` and `<tag .../>` element, and every comment, from `xml`.
std::string strip_element(std::string xml, const std::string& tag) {
  for (std::size_t a; (a = xml.find("<!--")) != std::string::npos;) {
    const std::size_t b = xml.find("-->", a);
    xml.erase(a, b == std::string::npos ? std::string::npos : b + 3 - a);
  }
  for (std::size_t a = 0; (a = xml.find("<" + tag, a)) != std::string::npos;) {
    const char next = a + 1 + tag.size() < xml.size() ? xml[a + 1 + tag.size()] : '>';
    if (next != '>' && next != '/' && next != ' ' && next != '\t' && next != '\n') {  // a longer name
      ++a;
      continue;
    }
    const std::size_t open_end = xml.find('>', a);
    if (open_end == std::string::npos) break;
    std::size_t end = open_end + 1;
    if (xml[open_end - 1] != '/') {
      const std::size_t close = xml.find("</" + tag + ">", open_end);
      end = close == std::string::npos ? std::string::npos : close + tag.size() + 3;
    }
    xml.erase(a, end == std::string::npos ? std::string::npos : end - a);
  }
  return xml;
}

// The domain config for `options`: the profile, and after it an XML fragment with what the
// options add. Cyclone 0.10 merges a later fragment into the file element by element, but appends
// to lists: a fragment's NetworkInterface is used besides the file's `lo`, not instead of it
// (checked with the config trace). So with interfaces given, the profile goes in as text without
// its <Interfaces> and <Peers>; everything else in it stays (AllowMulticast false in ours).
// The builtin security plugins (Cyclone DDS 0.10). Debian ships them outside the loader's path,
// so each is named by its full path (libddsc0debian's /usr/lib/x86_64-linux-gnu/libddsc0debian/).
std::string security_config(const ParticipantOptions::Security& sec) {
  if (!sec.enabled()) return "";
  const std::string dir = TDAHER_CYCLONE_SECURITY_DIR;
  const auto library = [&](const char* name, const char* init, const char* fini) {
    return std::string("<Library path=\"") + dir + "/" + name + "\" initFunction=\"" + init + "\" finalizeFunction=\"" +
           fini + "\"/>";
  };
  return "<Security><Authentication>" +
         library("libdds_security_auth.so", "init_authentication", "finalize_authentication") +
         "<IdentityCA>file:" + sec.ca + "</IdentityCA><IdentityCertificate>file:" + sec.certificate +
         "</IdentityCertificate><PrivateKey>file:" + sec.private_key + "</PrivateKey></Authentication>" +
         "<AccessControl>" + library("libdds_security_ac.so", "init_access_control", "finalize_access_control") +
         "<PermissionsCA>file:" + sec.ca + "</PermissionsCA><Governance>file:" + sec.governance +
         "</Governance><Permissions>file:" + sec.permissions + "</Permissions></AccessControl>" + "<Cryptographic>" +
         library("libdds_security_crypto.so", "init_crypto", "finalize_crypto") + "</Cryptographic></Security>";
}

std::string domain_config(const ParticipantOptions& options, const std::string& profile) {
  std::string config = "file://" + profile;
  std::string general, discovery;
  if (!options.interfaces.empty()) {
    std::ifstream in(profile);
    std::stringstream text;
    text << in.rdbuf();
    std::string xml = text.str();
    if (const auto decl = xml.find("<?xml"), end = xml.find("?>", decl); end != std::string::npos) {
      xml.erase(decl, end + 2 - decl);  // no declaration inside the config string
    }
    xml = strip_element(strip_element(xml, "Interfaces"), "Peers");
    if (xml.find("NetworkInterfaceAddress") != std::string::npos) {
      throw Error("Cyclone DDS: profile '" + profile +
                  "' sets General/NetworkInterfaceAddress; remove it to choose the interfaces with the options");
    }
    config = xml;
    general = "<Interfaces>";
    for (const std::string& address : options.interfaces) {
      general += "<NetworkInterface address=\"" + address + "\"/>";
      discovery += "<Peer address=\"" + address + "\"/>";  // this host's other processes
    }
    general += "</Interfaces>";
  }
  for (const std::string& peer : options.peers) discovery += "<Peer address=\"" + peer + "\"/>";  // IPv4, checked
  if (options.max_message_size != 0) {  // a later config's scalars override the profile's
    general += "<MaxMessageSize>" + std::to_string(options.max_message_size) + "B</MaxMessageSize><FragmentSize>" +
               std::to_string(options.max_message_size - 128) + "B</FragmentSize>";
  }
  std::string fragment;
  if (!general.empty()) fragment += "<General>" + general + "</General>";
  if (!discovery.empty()) fragment += "<Discovery><Peers>" + discovery + "</Peers></Discovery>";
  // Only iceoryx could share memory here, and only if a profile turned it on.
  if (options.udp_only) fragment += "<SharedMemory><Enable>false</Enable></SharedMemory>";
  fragment += security_config(options.security);
  if (!fragment.empty()) config += ",<CycloneDDS><Domain id=\"any\">" + fragment + "</Domain></CycloneDDS>";
  return config;
}

class CycloneParticipant;

template <class M> class CycloneWriter final : public detail::Endpoint {
 public:
  CycloneWriter(std::shared_ptr<CycloneParticipant> owner, dds_entity_t w, std::string topic,
                std::chrono::milliseconds liveliness_lease)
      : owner_(std::move(owner)), writer_(w), topic_(std::move(topic)) {
    if (liveliness_lease.count() > 0) asserter_.emplace(liveliness_lease, [w] { dds_assert_liveliness(w); });
  }
  ~CycloneWriter() override {
    asserter_.reset();
    dds_delete(writer_);
  }

  const std::string& topic() const override { return topic_; }
  std::size_t matched() const override {
    dds_publication_matched_status_t st{};
    return dds_get_publication_matched_status(writer_, &st) == DDS_RETCODE_OK ? st.current_count : 0;
  }
  bool write(const void* sample) override {
    auto wire = view<typename WireOf<M>::type>(*static_cast<const M*>(sample));
    const dds_return_t rc = dds_write(writer_, &wire);
    if (rc == DDS_RETCODE_OK) return true;
    if (rc == DDS_RETCODE_TIMEOUT || rc == DDS_RETCODE_OUT_OF_RESOURCES) return false;
    throw Error("Cyclone DDS: write on '" + topic_ + "' failed: " + rc_text(rc));
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, to_duration(timeout)) == DDS_RETCODE_OK;
  }
  bool take(void*, std::chrono::milliseconds, WriterId*) override { throw Error("take() on a writer"); }
  bool writer_alive(WriterId) const override { throw Error("writer_alive() on a writer"); }
  void on_data_available(std::function<void()>) override { throw Error("listener on a writer"); }

 private:
  std::shared_ptr<CycloneParticipant> owner_;
  dds_entity_t writer_;
  std::string topic_;
  std::optional<detail::LivelinessAsserter> asserter_;  // with a liveliness lease (qos_for)
};

template <class M> class CycloneReader final : public detail::Endpoint {
 public:
  // Creates the reader itself, with its liveliness listener from the start.
  CycloneReader(std::shared_ptr<CycloneParticipant> owner, dds_entity_t participant, dds_entity_t topic_entity,
                const dds_qos_t* qos, std::string topic)
      : owner_(std::move(owner)), topic_(std::move(topic)) {
    dds_listener_t* l = make_listener(false);
    reader_ = dds_create_reader(participant, topic_entity, qos, l);
    dds_delete_listener(l);
    if (reader_ < 0) throw Error("Cyclone DDS: cannot create a reader on '" + topic_ + "': " + rc_text(reader_));
    // take() waits on a waitset triggered by any sample present in the reader.
    waitset_ = dds_create_waitset(participant);
    const dds_entity_t cond = dds_create_readcondition(reader_, DDS_ANY_STATE);
    const dds_return_t rc = (waitset_ < 0 || cond < 0) ? DDS_RETCODE_ERROR : dds_waitset_attach(waitset_, cond, 0);
    if (rc < 0) {
      dds_delete(reader_);
      if (waitset_ > 0) dds_delete(waitset_);
      throw Error("Cyclone DDS: cannot create the waitset of reader '" + topic_ + "': " + rc_text(rc));
    }
  }
  ~CycloneReader() override {
    dds_set_listener(reader_, nullptr);  // waits for a running callback to return
    dds_delete(waitset_);
    dds_delete(reader_);  // also deletes the read condition
  }

  const std::string& topic() const override { return topic_; }
  std::size_t matched() const override {
    dds_subscription_matched_status_t st{};
    return dds_get_subscription_matched_status(reader_, &st) == DDS_RETCODE_OK ? st.current_count : 0;
  }
  bool write(const void*) override { throw Error("write() on a reader"); }
  bool wait_for_acks(std::chrono::milliseconds) override { throw Error("wait_for_acks() on a reader"); }

  bool writer_alive(WriterId writer) const override {
    {
      std::lock_guard lock(alive_mu_);
      if (not_alive_.count(writer) > 0) return false;
    }
    std::vector<dds_instance_handle_t> handles(64);
    for (;;) {
      const dds_return_t n = dds_get_matched_publications(reader_, handles.data(), handles.size());
      if (n < 0) return false;
      if (static_cast<std::size_t>(n) <= handles.size()) {
        return std::find(handles.begin(), handles.begin() + n, writer) != handles.begin() + n;
      }
      handles.resize(static_cast<std::size_t>(n));  // more writers than room: ask again
    }
  }

  bool take(void* out, std::chrono::milliseconds timeout, WriterId* from) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      void* buf[1] = {nullptr};  // null: Cyclone loans the sample, no allocation here
      dds_sample_info_t info;
      const dds_return_t n = dds_take(reader_, buf, &info, 1, 1);
      if (n < 0) throw Error("Cyclone DDS: take on '" + topic_ + "' failed: " + rc_text(n));
      if (n > 0) {
        const bool valid = info.valid_data;  // false for a writer's unregister/dispose notice
        if (valid) copy_from(*static_cast<typename WireOf<M>::type*>(buf[0]), *static_cast<M*>(out));
        if (valid && from != nullptr) *from = info.publication_handle;
        dds_return_loan(reader_, buf, n);
        if (valid) return true;
        continue;
      }
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::nanoseconds::zero()) return false;
      std::lock_guard lock(wait_mu_);  // one waiter per waitset
      const dds_return_t w = dds_waitset_wait(waitset_, nullptr, 0, to_duration(left));
      if (w < 0) throw Error("Cyclone DDS: wait on '" + topic_ + "' failed: " + rc_text(w));
    }
  }
  void on_data_available(std::function<void()> callback) override {
    const bool set = static_cast<bool>(callback);
    {
      std::lock_guard lock(mu_);  // waits for a running callback
      callback_ = std::move(callback);
    }
    // Outside mu_: dds_set_listener waits for running callbacks, which take mu_. It replaces
    // the whole listener, so the liveliness callback goes in again.
    dds_listener_t* l = make_listener(set);
    const dds_return_t rc = dds_set_listener(reader_, l);
    dds_delete_listener(l);  // Cyclone copies it
    if (rc < 0) throw Error("Cyclone DDS: cannot set the listener of '" + topic_ + "': " + rc_text(rc));
  }

 private:
  // mu_ is held while the callback runs: callbacks never overlap, and replacing or clearing the
  // callback returns only once a running one has finished.
  void fire() {
    std::lock_guard lock(mu_);
    if (callback_) callback_();
  }
  // The liveliness callback, and the data callback when `data`.
  dds_listener_t* make_listener(bool data) {
    dds_listener_t* l = dds_create_listener(this);
    if (l == nullptr) throw Error("Cyclone DDS: out of memory creating a listener for '" + topic_ + "'");
    dds_lset_liveliness_changed(l, [](dds_entity_t, const dds_liveliness_changed_status_t st, void* self) {
      static_cast<CycloneReader*>(self)->liveliness_changed(st);
    });
    if (data) dds_lset_data_available(l, [](dds_entity_t, void* self) { static_cast<CycloneReader*>(self)->fire(); });
    return l;
  }
  void liveliness_changed(const dds_liveliness_changed_status_t& st) {
    std::lock_guard lock(alive_mu_);
    if (st.not_alive_count_change > 0) not_alive_.insert(st.last_publication_handle);
    if (st.not_alive_count_change < 0 || st.alive_count_change > 0) not_alive_.erase(st.last_publication_handle);
  }

  std::shared_ptr<CycloneParticipant> owner_;
  dds_entity_t reader_;
  dds_entity_t waitset_ = 0;
  std::string topic_;
  std::mutex mu_, wait_mu_;
  std::function<void()> callback_;
  mutable std::mutex alive_mu_;
  std::set<WriterId> not_alive_;  // writers whose liveliness lease lapsed (a stopped process)
};

class CycloneParticipant final : public detail::ParticipantImpl {
 public:
  CycloneParticipant(const ParticipantOptions& options, const std::string& profile)
      : ParticipantImpl(options), domain_(static_cast<dds_domainid_t>(options.domain_id)) {
    // Extra peers are added to the profile's (DdsProcess.*via_peers_option checks that discovery
    // then works).
    DomainRegistry::instance().acquire(domain_, domain_config(options, profile));
    participant_ = dds_create_participant(domain_, nullptr, nullptr);
    if (participant_ < 0) {
      DomainRegistry::instance().release(domain_);
      throw Error("Cyclone DDS: cannot create a participant on domain " + std::to_string(domain_) + " (profile '" +
                  profile + "'): " + rc_text(participant_));
    }
  }
  ~CycloneParticipant() override {
    dds_delete(participant_);  // deletes its topics too
    DomainRegistry::instance().release(domain_);
  }

  std::unique_ptr<detail::Endpoint> create(detail::Kind kind, bool is_writer) override {
    return detail::dispatch(kind, [&](auto tag) -> std::unique_ptr<detail::Endpoint> {
      using M = typename decltype(tag)::type;
      const std::string name = detail::make_topic_name(options().run, kind);
      const dds_entity_t topic = topic_for(name, WireOf<M>::desc());
      const detail::QosSpec spec = detail::qos_for(kind);
      const Qos qos(spec);
      auto self = std::static_pointer_cast<CycloneParticipant>(shared_from_this());
      if (is_writer) {
        const dds_entity_t w = dds_create_writer(participant_, topic, qos.q, nullptr);
        if (w < 0) throw Error("Cyclone DDS: cannot create a writer on '" + name + "': " + rc_text(w));
        return std::make_unique<CycloneWriter<M>>(self, w, name, spec.liveliness_lease);
      }
      return std::make_unique<CycloneReader<M>>(self, participant_, topic, qos.q, name);
    });
  }

 private:
  dds_entity_t topic_for(const std::string& name, const dds_topic_descriptor_t* desc) {
    std::lock_guard lock(mu_);
    if (auto it = topics_.find(name); it != topics_.end()) return it->second;
    const dds_entity_t topic = dds_create_topic(participant_, desc, name.c_str(), nullptr, nullptr);
    if (topic < 0) throw Error("Cyclone DDS: cannot create topic '" + name + "': " + rc_text(topic));
    topics_.emplace(name, topic);
    return topic;
  }

  dds_domainid_t domain_;
  dds_entity_t participant_ = 0;
  std::mutex mu_;
  std::map<std::string, dds_entity_t> topics_;
};

}  // namespace
}  // namespace tdaher::dds::cyclone

namespace tdaher::dds::detail {

std::shared_ptr<ParticipantImpl> make_cyclone_participant(const ParticipantOptions& options,
                                                          const std::string& profile) {
  return std::make_shared<cyclone::CycloneParticipant>(options, profile);
}

}  // namespace tdaher::dds::detail
