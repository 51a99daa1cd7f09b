// Outsiders on a run's domain: participants written with the vendors' own APIs against the IDL
// (the generated types, the topic names of the wire contract), not through tdaher::dds, so that
// they cannot share its bugs. Each joins with the project's loopback profile, as a second program
// on the same machine would, and attacks the README's FetchReach run (Fast DDS domain 124, Cyclone
// DDS domain 125):
//  - a reliable, keep-all reader of the batches topic that never reads: the run must still end on
//    time (a keep-all batch writer let it fill the replay's history and block every write);
//  - a writer of every message a node takes, in the run's name but without its run instance id
//    (which `tdaher train` draws anew for each run): valid-looking weights of an untrained policy
//    with ever higher versions, a normaliser batch that claims 10,000 env steps, eval results of a
//    version far ahead and of a failed round, plausible episodes and batch requests. The run must
//    learn as if alone: its budget, rows and success untouched, the messages counted as dropped
//    by the nodes that got them.
#include <dds/dds.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "tdaher/idl/fastdds/tdaherPubSubTypes.h"
extern "C" {
#include "tdaher/idl/cyclone/tdaher.h"
}
#include "tdaher/config/config.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/dds/dds.h"
#include "tdaher_process.h"

namespace {

using tdaher::nodes::test::children_running;
using tdaher::nodes::test::last_row;
using tdaher::nodes::test::node_logs;
using tdaher::nodes::test::Process;
using tdaher::nodes::test::read_file;
using tdaher::nodes::test::recent_test_success;
using tdaher::nodes::test::rows_without_wall_time;
using tdaher::nodes::test::Scratch;
using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

const std::string kProfiles = TDAHER_PROFILE_DIR;

// A reader on one topic that holds what it gets and never takes it.
class StalledReader {
 public:
  virtual ~StalledReader() = default;
  virtual int matched_writers() = 0;  // writers it has matched so far
};

class FastStalledReader : public StalledReader {
 public:
  FastStalledReader(int domain, const std::string& topic_name) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    EXPECT_EQ(factory->load_XML_profiles_file(kProfiles + "/fastdds_local.xml"),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    participant_ = factory->create_participant_with_profile(domain, "tdaher");
    if (participant_ == nullptr) throw std::runtime_error("Fast DDS: no participant");
    fdds::TypeSupport type(new tdaher::BatchPubSubType());
    type.register_type(participant_);
    fdds::Topic* topic = participant_->create_topic(topic_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::Subscriber* sub = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_samples = 4;
    q.resource_limits().max_instances = 1;
    q.resource_limits().max_samples_per_instance = 4;
    reader_ = topic && sub ? sub->create_datareader(topic, q) : nullptr;
    if (reader_ == nullptr) throw std::runtime_error("Fast DDS: no reader on " + topic_name);
  }
  ~FastStalledReader() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  int matched_writers() override {
    fdds::SubscriptionMatchedStatus st;
    reader_->get_subscription_matched_status(st);
    return st.total_count;
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

class CycloneStalledReader : public StalledReader {
 public:
  CycloneStalledReader(int domain, const std::string& topic_name) {
    domain_ = dds_create_domain(static_cast<dds_domainid_t>(domain),
                                ("file://" + kProfiles + "/cyclonedds_local.xml").c_str());
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    if (participant_ < 0) throw std::runtime_error("Cyclone DDS: no participant");
    const dds_entity_t topic = dds_create_topic(participant_, &tdaher_Batch_desc, topic_name.c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(q, 4, 1, 4);
    reader_ = dds_create_reader(participant_, topic, q, nullptr);
    dds_delete_qos(q);
    if (reader_ < 0) throw std::runtime_error("Cyclone DDS: no reader on " + topic_name);
  }
  ~CycloneStalledReader() override {
    dds_delete(participant_);
    dds_delete(domain_);
  }
  int matched_writers() override {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(reader_, &st);
    return static_cast<int>(st.total_count);
  }

 private:
  dds_entity_t domain_ = 0, participant_ = 0, reader_ = 0;
};

void expect_a_stalled_batch_reader_does_not_stall_the_run(const std::string& vendor, int domain) {
  Scratch scratch("stalled_" + vendor, domain);
  // The wire contract's topic name for run "stalled": "<run>/batches".
  std::unique_ptr<StalledReader> outsider;
  if (vendor == "fastdds")
    outsider = std::make_unique<FastStalledReader>(domain, "stalled/batches");
  else
    outsider = std::make_unique<CycloneStalledReader>(domain, "stalled/batches");
  Process train({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2", "--run", "stalled",
                 "--run-dir", (scratch.dir / "run").string(), "--set", "dds.vendor=" + vendor, "--set",
                 "dds.domain_id=" + std::to_string(domain), "--set", "train.max_env_steps=3000"},
                scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const int code = train.wait(300s);
  const std::string out = read_file((scratch.dir / "train.out").string());
  EXPECT_GE(outsider->matched_writers(), 1) << "the outsider never matched the replay's batch writer";
  ASSERT_EQ(code, 0) << out;
  const auto [steps, success] = last_row(scratch.dir / "run" / "progress.csv");
  EXPECT_GE(steps, 3000) << out;
  std::printf("%s: with a stalled outside batch reader the run ended at %lld env steps, test success %.2f\n",
              vendor.c_str(), steps, success);
}

// ---- An outsider that writes the run's messages without its run instance id.

// What the attacks write, vendor-neutral; each vendor's writer turns it into its generated type.
struct Forgery {
  std::string run;
  std::uint64_t run_id = 0;  // not the run's: the outsider never read it
};

class Attacker {
 public:
  virtual ~Attacker() = default;
  virtual bool weights(const Forgery& f, std::uint32_t version, const std::vector<float>& params) = 0;
  // A normaliser batch of `episodes` FetchReach episodes (obs 10, goal 3, action 4, T = 50).
  virtual bool normalizer_batch(const Forgery& f, std::uint32_t episodes) = 0;
  virtual bool eval(const Forgery& f, std::uint32_t actor, std::uint32_t version, float success) = 0;
  // A FetchReach episode whose goals are reached at every step (so its return, 0, agrees).
  virtual bool episode(const Forgery& f, std::uint32_t actor, std::uint64_t seq) = 0;
  virtual bool request(const Forgery& f, std::uint32_t credits) = 0;
  // The replay's flow control: `accept` false tells the actors to pause.
  virtual bool flow(const Forgery& f, bool accept) = 0;
  virtual int weights_readers() = 0;  // readers its weights writer has matched
};

constexpr std::uint32_t kT = 50, kObs = 10, kGoal = 3, kAction = 4;

std::vector<float> filled(std::size_t n, float v) { return std::vector<float>(n, v); }

class FastAttacker : public Attacker {
 public:
  // `weights_only`: no writers but the weights one (so that it matches no reader of the others).
  FastAttacker(int domain, const std::string& run, bool weights_only = false) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    EXPECT_EQ(factory->load_XML_profiles_file(kProfiles + "/fastdds_local.xml"),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    participant_ = factory->create_participant_with_profile(domain, "tdaher");
    if (participant_ == nullptr) throw std::runtime_error("Fast DDS: no participant");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    weights_ = writer(new tdaher::PolicyWeightsPubSubType(), run + "/weights");
    if (weights_only) return;
    batches_ = writer(new tdaher::BatchPubSubType(), run + "/batches");
    evals_ = writer(new tdaher::EvalResultPubSubType(), run + "/eval");
    episodes_ = writer(new tdaher::EpisodePubSubType(), run + "/episodes");
    requests_ = writer(new tdaher::BatchRequestPubSubType(), run + "/batch_requests");
    flow_ = writer(new tdaher::FlowControlPubSubType(), run + "/flow");
  }
  ~FastAttacker() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  bool weights(const Forgery& f, std::uint32_t version, const std::vector<float>& params) override {
    tdaher::PolicyWeights w;
    w.run(f.run);
    w.run_id(f.run_id);
    w.version(version);
    w.params(params);
    return weights_->write(&w);
  }
  bool normalizer_batch(const Forgery& f, std::uint32_t episodes) override {
    const std::size_t n = std::size_t{episodes} * kT;
    tdaher::Batch b;
    b.run(f.run);
    b.run_id(f.run_id);
    b.kind(tdaher::NORMALIZER_BATCH);
    b.size(static_cast<std::uint32_t>(n));
    b.obs_dim(kObs);
    b.goal_dim(kGoal);
    b.action_dim(kAction);
    b.o(filled(n * kObs, 0.5f));
    b.g(filled(n * kGoal, 1.0f));
    b.u(filled(n * kAction, 0.0f));
    b.o2(filled(n * kObs, 0.5f));
    b.r(filled(n, 0.0f));
    b.episodes(episodes);
    b.successes(episodes);
    return batches_->write(&b);
  }
  bool eval(const Forgery& f, std::uint32_t actor, std::uint32_t version, float success) override {
    tdaher::EvalResult e;
    e.run(f.run);
    e.run_id(f.run_id);
    e.actor_id(actor);
    e.policy_version(version);
    e.episodes(10);
    e.success_rate(success);
    e.mean_return(success > 0.5f ? 0.0f : -50.0f);
    return evals_->write(&e);
  }
  bool episode(const Forgery& f, std::uint32_t actor, std::uint64_t seq) override {
    tdaher::Episode e;
    e.run(f.run);
    e.run_id(f.run_id);
    e.actor_id(actor);
    e.episode_seq(seq);
    e.obs_dim(kObs);
    e.goal_dim(kGoal);
    e.action_dim(kAction);
    e.steps(kT);
    e.o(filled((kT + 1) * kObs, 1.0f));
    e.ag(filled((kT + 1) * kGoal, 1.0f));
    e.g(filled(kT * kGoal, 1.0f));
    e.u(filled(kT * kAction, 0.0f));
    e.success(true);
    e.episode_return(0.0f);
    return episodes_->write(&e);
  }
  bool request(const Forgery& f, std::uint32_t credits) override {
    tdaher::BatchRequest r;
    r.run(f.run);
    r.run_id(f.run_id);
    r.credits(credits);
    return requests_->write(&r);
  }
  bool flow(const Forgery& f, bool accept) override {
    tdaher::FlowControl c;
    c.run(f.run);
    c.run_id(f.run_id);
    c.accept_episodes(accept);
    return flow_->write(&c);
  }
  int weights_readers() override {
    fdds::PublicationMatchedStatus st;
    weights_->get_publication_matched_status(st);
    return st.current_count;
  }

 private:
  fdds::DataWriter* writer(eprosima::fastdds::dds::TopicDataType* pubsub, const std::string& topic_name) {
    fdds::TypeSupport type(pubsub);
    type.register_type(participant_);
    fdds::Topic* topic = participant_->create_topic(topic_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 8;
    // The liveliness that the run's weights readers request (manual by topic, a lease within 2 s;
    // each write asserts it): without it the forgeries would not even match them (dds.cc
    // qos_for), and the actors' own checks would go untested.
    q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(1, 0);
    fdds::DataWriter* w = topic ? publisher_->create_datawriter(topic, q) : nullptr;
    if (w == nullptr) throw std::runtime_error("Fast DDS: no writer on " + topic_name);
    return w;
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter *weights_ = nullptr, *batches_ = nullptr, *evals_ = nullptr, *episodes_ = nullptr,
                   *requests_ = nullptr, *flow_ = nullptr;
};

// A view of a vector as an idlc sequence (dds_write serialises before it returns).
dds_sequence_float view(std::vector<float>& v) {
  dds_sequence_float s{};
  s._maximum = s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = v.data();
  s._release = false;
  return s;
}

class CycloneAttacker : public Attacker {
 public:
  CycloneAttacker(int domain, const std::string& run, bool weights_only = false) {
    domain_ = dds_create_domain(static_cast<dds_domainid_t>(domain),
                                ("file://" + kProfiles + "/cyclonedds_local.xml").c_str());
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    if (participant_ < 0) throw std::runtime_error("Cyclone DDS: no participant");
    weights_ = writer(&tdaher_PolicyWeights_desc, run + "/weights");
    if (weights_only) return;
    batches_ = writer(&tdaher_Batch_desc, run + "/batches");
    evals_ = writer(&tdaher_EvalResult_desc, run + "/eval");
    episodes_ = writer(&tdaher_Episode_desc, run + "/episodes");
    requests_ = writer(&tdaher_BatchRequest_desc, run + "/batch_requests");
    flow_ = writer(&tdaher_FlowControl_desc, run + "/flow");
  }
  ~CycloneAttacker() override {
    dds_delete(participant_);
    dds_delete(domain_);
  }
  bool weights(const Forgery& f, std::uint32_t version, const std::vector<float>& params) override {
    std::vector<float> p = params;
    tdaher_PolicyWeights w{};
    w.run = const_cast<char*>(f.run.c_str());
    w.run_id = f.run_id;
    w.version = version;
    w.params = view(p);
    return dds_write(weights_, &w) == DDS_RETCODE_OK;
  }
  bool normalizer_batch(const Forgery& f, std::uint32_t episodes) override {
    const std::size_t n = std::size_t{episodes} * kT;
    std::vector<float> o = filled(n * kObs, 0.5f), g = filled(n * kGoal, 1.0f), u = filled(n * kAction, 0.0f), o2 = o,
                       r = filled(n, 0.0f);
    tdaher_Batch b{};
    b.run = const_cast<char*>(f.run.c_str());
    b.run_id = f.run_id;
    b.kind = tdaher_NORMALIZER_BATCH;
    b.size = static_cast<std::uint32_t>(n);
    b.obs_dim = kObs;
    b.goal_dim = kGoal;
    b.action_dim = kAction;
    b.o = view(o);
    b.g = view(g);
    b.u = view(u);
    b.o2 = view(o2);
    b.r = view(r);
    b.episodes = b.successes = episodes;
    return dds_write(batches_, &b) == DDS_RETCODE_OK;
  }
  bool eval(const Forgery& f, std::uint32_t actor, std::uint32_t version, float success) override {
    tdaher_EvalResult e{};
    e.run = const_cast<char*>(f.run.c_str());
    e.run_id = f.run_id;
    e.actor_id = actor;
    e.policy_version = version;
    e.episodes = 10;
    e.success_rate = success;
    e.mean_return = success > 0.5f ? 0.0f : -50.0f;
    return dds_write(evals_, &e) == DDS_RETCODE_OK;
  }
  bool episode(const Forgery& f, std::uint32_t actor, std::uint64_t seq) override {
    std::vector<float> o = filled((kT + 1) * kObs, 1.0f), ag = filled((kT + 1) * kGoal, 1.0f),
                       g = filled(kT * kGoal, 1.0f), u = filled(kT * kAction, 0.0f);
    tdaher_Episode e{};
    e.run = const_cast<char*>(f.run.c_str());
    e.run_id = f.run_id;
    e.actor_id = actor;
    e.episode_seq = seq;
    e.obs_dim = kObs;
    e.goal_dim = kGoal;
    e.action_dim = kAction;
    e.steps = kT;
    e.o = view(o);
    e.ag = view(ag);
    e.g = view(g);
    e.u = view(u);
    e.success = true;
    e.episode_return = 0.0f;
    return dds_write(episodes_, &e) == DDS_RETCODE_OK;
  }
  bool request(const Forgery& f, std::uint32_t credits) override {
    tdaher_BatchRequest r{};
    r.run = const_cast<char*>(f.run.c_str());
    r.run_id = f.run_id;
    r.credits = credits;
    return dds_write(requests_, &r) == DDS_RETCODE_OK;
  }
  bool flow(const Forgery& f, bool accept) override {
    tdaher_FlowControl c{};
    c.run = const_cast<char*>(f.run.c_str());
    c.run_id = f.run_id;
    c.accept_episodes = accept;
    return dds_write(flow_, &c) == DDS_RETCODE_OK;
  }
  int weights_readers() override {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(weights_, &st);
    return static_cast<int>(st.current_count);
  }

 private:
  dds_entity_t writer(const dds_topic_descriptor_t* desc, const std::string& topic_name) {
    const dds_entity_t topic = dds_create_topic(participant_, desc, topic_name.c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
    dds_qset_liveliness(q, DDS_LIVELINESS_MANUAL_BY_TOPIC, DDS_SECS(1));  // as FastAttacker's
    const dds_entity_t w = dds_create_writer(participant_, topic, q, nullptr);
    dds_delete_qos(q);
    if (w < 0) throw std::runtime_error("Cyclone DDS: no writer on " + topic_name);
    return w;
  }

  dds_entity_t domain_ = 0, participant_ = 0;
  dds_entity_t weights_ = 0, batches_ = 0, evals_ = 0, episodes_ = 0, requests_ = 0, flow_ = 0;
};

// The outsider for `vendor` ("fastdds" or "cyclonedds"), written with that vendor's own API.
std::unique_ptr<Attacker> make_attacker(const std::string& vendor, int domain, const std::string& run,
                                        bool weights_only = false) {
  if (vendor == "fastdds") return std::make_unique<FastAttacker>(domain, run, weights_only);
  return std::make_unique<CycloneAttacker>(domain, run, weights_only);
}

// The count before `what` ("of another run instance", "unexpected") in the drops of a node's last
// line ("N dropped (F of another run instance, I invalid, U unexpected, W unsent)"), summed over
// the lines that have one.
long long drops(const std::string& log, const std::string& role, const std::string& what) {
  const std::regex line(role + ": (stopping|done);.*dropped \\([^)]*?(\\d+) " + what);
  long long n = 0;
  for (std::sregex_iterator it(log.begin(), log.end(), line), end; it != end; ++it) n += std::stoll((*it)[2]);
  return n;
}
long long foreign_drops(const std::string& log, const std::string& role) {
  return drops(log, role, "of another run instance");
}

// Weights that every check but the run instance (and writer) passes: an untrained policy of a
// FetchReach run's shape.
std::vector<float> untrained_reach_policy() {
  const auto cfg = tdaher::config::load(TDAHER_CONFIG_DIR "/fetch_reach.yaml", {"seed=99"});
  return tdaher::learner::Ddpg(tdaher::experiment::ddpg_config(cfg)).policy_parameters();
}

// `tdaher train` of FetchReach with 2 actor processes, the attacked run.
std::vector<std::string> reach_train_args(const std::string& run, const fs::path& run_dir, const std::string& vendor,
                                          int domain) {
  return {"train",
          "--config",
          TDAHER_CONFIG_DIR "/fetch_reach.yaml",
          "--actors",
          "2",
          "--run",
          run,
          "--run-dir",
          run_dir.string(),
          "--set",
          "dds.vendor=" + vendor,
          "--set",
          "dds.domain_id=" + std::to_string(domain)};
}

void expect_a_forging_outsider_changes_nothing(const std::string& vendor, int domain) {
  Scratch scratch("forged_" + vendor, domain);
  const std::string run = "forged";
  const fs::path run_dir = scratch.dir / "run";
  const std::unique_ptr<Attacker> outsider = make_attacker(vendor, domain, run);
  const std::vector<float> untrained = untrained_reach_policy();
  Process train(reach_train_args(run, run_dir, vendor, domain), scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  std::mt19937_64 rng(7);
  const auto until = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(240s);
  int rounds = 0;
  while (train.running() && std::chrono::steady_clock::now() < until) {
    const Forgery f{run, rng() | 1};  // an instance id of its own (the run's is random too)
    const auto k = static_cast<std::uint32_t>(rounds);
    outsider->weights(f, 1000000 + k, untrained);
    outsider->normalizer_batch(f, 200);  // 10,000 env steps: the whole budget
    outsider->eval(f, 0, 99999 + k, 1.0f);
    outsider->eval(f, 1, k, 0.0f);
    outsider->episode(f, 0, 1000000 + k);
    outsider->request(f, 4);
    ++rounds;
    std::this_thread::sleep_for(200ms);
  }
  const int code = train.wait(60s);
  const std::string out = read_file((scratch.dir / "train.out").string());
  ASSERT_EQ(code, 0) << out;
  // The budget (10 epochs of 1,000 env steps) and the rows are the run's own.
  const auto rows = rows_without_wall_time(run_dir / "progress.csv");
  ASSERT_GE(rows.size(), 2u) << out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].substr(0, rows[i].find(',')), std::to_string(i - 1)) << "a row out of order: " << rows[i];
  }
  const auto [steps, success] = last_row(run_dir / "progress.csv");
  EXPECT_GE(steps, 10000) << out;
  EXPECT_LE(steps, 12000) << "the budget was counted from forged data\n" << out;
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8)
      << "the forged weights or eval results reached the run\n"
      << out;
  // Every node that took a forged message counted it.
  std::string actors;
  for (int i = 0; i < 2; ++i)
    actors += read_file((run_dir / "logs" / ("actor-" + std::to_string(i) + ".log")).string());
  const std::string replay = read_file((run_dir / "logs" / "replay.log").string());
  EXPECT_GT(foreign_drops(out, "learner"), 0) << out;
  EXPECT_GT(foreign_drops(replay, "replay"), 0) << replay;
  EXPECT_GT(foreign_drops(actors, "actor"), 0) << actors;
  std::printf(
      "%s: %d rounds of forged messages; the run ended at %lld env steps, test success %.2f; dropped as "
      "another run instance: learner %lld, replay %lld, actors %lld\n",
      vendor.c_str(), rounds, steps, success, foreign_drops(out, "learner"), foreign_drops(replay, "replay"),
      foreign_drops(actors, "actor"));
}

// The run id from train's first line ("run NAME (id HEX)"), once the run has written its first
// row; 0 if it ended or `until` passed first.
std::uint64_t run_id_after_first_row(Process& train, const fs::path& out_file, const std::string& run,
                                     const fs::path& run_dir, std::chrono::steady_clock::time_point until) {
  const std::regex id_line("run " + run + " \\(id ([0-9a-f]{16})\\)");
  std::smatch m;
  std::string out;
  while (train.running() && std::chrono::steady_clock::now() < until) {
    out = read_file(out_file.string());
    if (std::regex_search(out, m, id_line) && rows_without_wall_time(run_dir / "progress.csv").size() >= 2) {
      return std::stoull(m[1].str(), nullptr, 16);
    }
    std::this_thread::sleep_for(100ms);
  }
  return 0;
}

// An outsider that has the run id (from any message it read; here from train's first line, which
// prints it) writes weights of an untrained policy with ever higher versions through the run,
// from its own writer: the actors keep following the learner's writer.
void expect_weights_of_another_writer_to_be_refused(const std::string& vendor, int domain) {
  Scratch scratch("pinned_" + vendor, domain);
  const std::string run = "pinned";
  const fs::path run_dir = scratch.dir / "run";
  const std::unique_ptr<Attacker> outsider = make_attacker(vendor, domain, run, /*weights_only=*/true);
  const std::vector<float> untrained = untrained_reach_policy();
  Process train(reach_train_args(run, run_dir, vendor, domain), scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  // The run id, and the actors following the learner (a first row means they had its weights).
  const auto until = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(240s);
  const std::uint64_t id = run_id_after_first_row(train, scratch.dir / "train.out", run, run_dir, until);
  ASSERT_NE(id, 0u) << read_file(scratch.dir / "train.out");
  const Forgery f{run, id};
  std::string out;
  int written = 0;
  pid_t stopped = 0;
  for (std::uint32_t k = 0; train.running() && std::chrono::steady_clock::now() < until; ++k) {
    written += outsider->weights(f, 1000000 + k, untrained) ? 1 : 0;
    // Once the outsider has written for 2 s, the learner stops for 3 s (a loaded host): its
    // writer's 2 s liveliness lease lapses, and the outsider, which was writing all along, is
    // still not the learner's successor.
    if (k == 10) {
      const auto learners = children_running(train.pid(), " learner ");
      if (!learners.empty() && ::kill(learners.front(), SIGSTOP) == 0) stopped = learners.front();
    }
    if (k == 25 && stopped != 0) ::kill(stopped, SIGCONT);
    std::this_thread::sleep_for(200ms);
  }
  const int code = train.wait(60s);
  out = read_file((scratch.dir / "train.out").string());
  ASSERT_EQ(code, 0) << out;
  ASSERT_GT(written, 0) << "the outsider wrote nothing: the test proves nothing";
  const auto [steps, success] = last_row(run_dir / "progress.csv");
  EXPECT_GE(steps, 10000) << out;
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << "the outsider's weights reached the actors\n" << out;
  std::string actors;
  for (int i = 0; i < 2; ++i)
    actors += read_file((run_dir / "logs" / ("actor-" + std::to_string(i) + ".log")).string());
  EXPECT_NE(actors.find("from a writer other than the learner's"), std::string::npos) << actors;
  EXPECT_NE(stopped, 0) << "the learner was not paused: its lease never lapsed\n" << out;
  EXPECT_NE(actors.find("not following weights version"), std::string::npos)
      << "the learner's lease did not lapse while it was stopped\n"
      << actors;
  EXPECT_EQ(actors.find("following its successor"), std::string::npos) << actors;
  EXPECT_GT(drops(actors, "actor", "unexpected"), 0) << actors;
  std::printf(
      "%s: %d weights written with the run id by an outsider; the run ended at %lld env steps, test success "
      "%.2f; the actors dropped %lld weights as unexpected\n",
      vendor.c_str(), written, steps, success, drops(actors, "actor", "unexpected"));
}

// The last row's wall_s (progress.csv's fifth column).
double last_wall_s(const fs::path& csv) {
  const std::string text = read_file(csv.string());
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return std::stod(tdaher::nodes::test::csv_fields(last).at(4));
}

// An outsider that has the run id (it travels in clear in every message; here from train's
// first line) forges, from its own writers, the messages that steer a run: FlowControl stops at
// 20/s (the actors would pause), a normaliser batch of 2,000 episodes and then one of 200 every
// second (the learner would count the whole budget from them), eval results of 0.0 at the versions
// of the coming rounds, 5/s (the first result per actor id would be the round's), and batch
// requests. Each
// node binds those topics to their sender (nodes/sender_binding.h): the run's budget, rows and
// success are its own, and every node counts what it dropped as unexpected. With
// TDAHER_OUTSIDER_BASELINE=1 the same run first goes unattacked, and the attacked one may take
// at most 1.2 times its wall time (the bar; not in CI: two runs on a shared host vary).
void expect_forged_control_messages_with_the_run_id_to_change_nothing(const std::string& vendor, int domain) {
  Scratch scratch("steered_" + vendor, domain);
  const std::string run = "steered";
  double baseline_wall_s = -1;
  if (const char* b = std::getenv("TDAHER_OUTSIDER_BASELINE"); b != nullptr && std::string(b) == "1") {
    Process alone(reach_train_args(run, scratch.dir / "alone", vendor, domain), scratch.dir / "alone.out");
    ASSERT_TRUE(alone.started());
    ASSERT_EQ(alone.wait(300s), 0) << read_file(scratch.dir / "alone.out");
    baseline_wall_s = last_wall_s(scratch.dir / "alone" / "progress.csv");
  }
  const fs::path run_dir = scratch.dir / "run";
  const std::unique_ptr<Attacker> outsider = make_attacker(vendor, domain, run);
  Process train(reach_train_args(run, run_dir, vendor, domain), scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  const auto until = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(240s);
  const std::uint64_t id = run_id_after_first_row(train, scratch.dir / "train.out", run, run_dir, until);
  ASSERT_NE(id, 0u) << read_file(scratch.dir / "train.out");
  const Forgery f{run, id};
  int stops = 0, evals = 0;
  bool big_batch = false;
  for (int k = 0; train.running() && std::chrono::steady_clock::now() < until; ++k) {
    stops += outsider->flow(f, false) ? 1 : 0;
    if (!big_batch) big_batch = outsider->normalizer_batch(f, 2000);  // 100,000 env steps: ten budgets
    if (k % 20 == 0) outsider->normalizer_batch(f, 200);
    if (k % 4 == 0) {
      outsider->request(f, 4);
      // FetchReach: 10 weights versions per round; rounds past the last row's are still to come.
      const auto rows = rows_without_wall_time(run_dir / "progress.csv");
      const auto round = static_cast<std::uint32_t>(std::stoi(tdaher::nodes::test::csv_fields(rows.back()).at(0)));
      for (std::uint32_t r = round; r < round + 4; ++r) {
        for (std::uint32_t actor = 0; actor < 2; ++actor) evals += outsider->eval(f, actor, r * 10, 0.0f) ? 1 : 0;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  const int code = train.wait(60s);
  const std::string out = read_file((scratch.dir / "train.out").string());
  ASSERT_EQ(code, 0) << out << node_logs(run_dir);
  ASSERT_TRUE(big_batch) << "the outsider could not write its normaliser batch: the test proves nothing";
  const auto rows = rows_without_wall_time(run_dir / "progress.csv");
  ASSERT_GE(rows.size(), 3u) << out;
  // Rows as an undisturbed run has them: about 1,000 env steps and 400 updates each (10 versions
  // of 40). Actors deaf to the replay's pauses ran ahead: rows of 5,000-8,000 env steps, and the
  // budget reached with a third of the updates.
  bool passed_09 = false;
  long long steps_before = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto fields = tdaher::nodes::test::csv_fields(rows[i]);
    EXPECT_EQ(fields.at(0), std::to_string(i - 1)) << "a row out of order: " << rows[i];
    const long long row_steps = std::stoll(fields.at(1));
    EXPECT_LE(row_steps - steps_before, 2500) << "the actors ran ahead of the replay's pauses: " << rows[i] << "\n"
                                              << out;
    steps_before = row_steps;
    const double success = std::stod(fields.at(4));
    if (passed_09) {
      EXPECT_GE(success, 0.5) << "a forged eval result reached row " << rows[i] << "\n" << out;
    }
    passed_09 |= success >= 0.9;
  }
  const auto [steps, success] = last_row(run_dir / "progress.csv");
  EXPECT_GE(steps, 10000) << out;
  EXPECT_LE(steps, 12000) << "the budget was counted from the forged normaliser batches\n" << out;
  EXPECT_GE(std::stoll(tdaher::nodes::test::csv_fields(rows.back()).at(3)), 3000) << "too few updates\n" << out;
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << out;
  std::string actors;
  for (int i = 0; i < 2; ++i)
    actors += read_file((run_dir / "logs" / ("actor-" + std::to_string(i) + ".log")).string());
  const std::string replay = read_file((run_dir / "logs" / "replay.log").string());
  EXPECT_NE(actors.find("dropped flow control from a writer other than the replay's"), std::string::npos) << actors;
  EXPECT_NE(out.find("learner: dropped a batch from a writer other than the replay's"), std::string::npos) << out;
  EXPECT_NE(out.find("learner: dropped an eval result from a writer other than the actor "), std::string::npos) << out;
  EXPECT_NE(replay.find("replay: dropped a batch request from a writer other than the learner's"), std::string::npos)
      << replay;
  EXPECT_GT(drops(actors, "actor", "unexpected"), 0) << actors;
  EXPECT_GT(drops(out, "learner", "unexpected"), 0) << out;
  EXPECT_GT(drops(replay, "replay", "unexpected"), 0) << replay;
  EXPECT_GT(stops, 100) << "the outsider wrote few flow control stops: the test proves little";
  const double wall_s = last_wall_s(run_dir / "progress.csv");
  std::printf(
      "%s: with the run id, %d flow control stops, %d eval results and normaliser batches of 2,000 and 200 "
      "episodes forged; the run ended at %lld env steps, test success %.2f, %.1f s; dropped as unexpected: "
      "learner %lld, replay %lld, actors %lld\n",
      vendor.c_str(), stops, evals, steps, success, wall_s, drops(out, "learner", "unexpected"),
      drops(replay, "replay", "unexpected"), drops(actors, "actor", "unexpected"));
  if (baseline_wall_s > 0) {
    std::printf("%s: unattacked %.1f s, attacked %.1f s: %.2fx\n", vendor.c_str(), baseline_wall_s, wall_s,
                wall_s / baseline_wall_s);
    EXPECT_LE(wall_s, 1.2 * baseline_wall_s);
  }
}

// ---- A secured run (dds.security): nothing without the run's certificates gets in.

tdaher::dds::ParticipantOptions identity_options(const std::string& vendor, int domain, const std::string& run,
                                                 const fs::path& dir, const std::string& identity) {
  tdaher::dds::ParticipantOptions o;
  o.vendor = tdaher::dds::parse_vendor(vendor);
  o.domain_id = domain;
  o.run = run;
  const auto f = [&](const std::string& name) { return (dir / name).string(); };
  o.security = {f("ca.pem"), f(identity + ".pem"), f(identity + ".key"), f("governance.p7s"), f("permissions.p7s")};
  return o;
}

// In a child process, before this process has any DDS entity (Cyclone DDS takes one config per
// domain and process): whether the run's actor-0 certificate may create a weights writer (it must
// not) and an episodes writer (it must). Exit 0: both as they should be.
int actor_certificate_check(const std::string& vendor, int domain, const std::string& run, const fs::path& keys) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    int code = 0;
    try {
      tdaher::dds::Participant actor(identity_options(vendor, domain, run, keys, "actor-0"));
      try {
        (void)actor.writer<tdaher::dds::PolicyWeights>();
        code = 1;
      } catch (const tdaher::dds::Error&) {
      }
      (void)actor.writer<tdaher::dds::Episode>();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "actor certificate check: %s\n", e.what());
      code = 2;
    }
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void expect_a_secured_run_keeps_everyone_else_out(const std::string& vendor, int domain) {
  Scratch scratch("secured_" + vendor, domain);
  const std::string run = "secured";
  const fs::path keys = scratch.dir / "keys", other = scratch.dir / "other_ca", run_dir = scratch.dir / "run";
  for (const fs::path& dir : {keys, other}) {
    Process init({"security", "init", "--run", run, "--out", dir.string(), "--actors", "2"}, scratch.dir / "init.out");
    ASSERT_EQ(init.wait(60s), 0) << read_file(scratch.dir / "init.out");
  }
  // A valid actor certificate may not write weights: only the learner's may.
  EXPECT_EQ(actor_certificate_check(vendor, domain, run, keys), 0)
      << "1: an actor's certificate created a weights writer; 2: it could not write episodes";
  // Outsiders without security: a reader of the batches, a writer of forged weights.
  std::unique_ptr<StalledReader> reader;
  std::unique_ptr<Attacker> writer;
  if (vendor == "fastdds") {
    reader = std::make_unique<FastStalledReader>(domain, run + "/batches");
    writer = std::make_unique<FastAttacker>(domain, run, /*weights_only=*/true);
  } else {
    reader = std::make_unique<CycloneStalledReader>(domain, run + "/batches");
    writer = std::make_unique<CycloneAttacker>(domain, run, /*weights_only=*/true);
  }
  const std::vector<std::string> on_domain = {"--set", "dds.vendor=" + vendor, "--set",
                                              "dds.domain_id=" + std::to_string(domain)};
  std::vector<std::string> args = reach_train_args(run, run_dir, vendor, domain);
  args.insert(args.end(), {"--set", "dds.security.enabled=true", "--set", "dds.security.dir=" + keys.string()});
  Process train(args, scratch.dir / "train.out");
  ASSERT_TRUE(train.started());
  std::mt19937_64 rng(11);
  int forged = 0;
  bool asked_the_other_ca = false;
  while (train.running() && forged < 1500) {
    writer->weights({run, rng() | 1}, 1000000 + static_cast<std::uint32_t>(forged), filled(64, 0.5f));
    ++forged;
    std::this_thread::sleep_for(100ms);
    // Mid-run, a monitor with a certificate of another CA (its own permissions, signed by that
    // CA) must see no node.
    if (!asked_the_other_ca && fs::exists(run_dir / "progress.csv") &&
        rows_without_wall_time(run_dir / "progress.csv").size() >= 2) {
      std::vector<std::string> m = {
          "monitor", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--run", run,
          "--once",  "--set",    "dds.security.enabled=true",           "--set", "dds.security.dir=" + other.string()};
      m.insert(m.end(), on_domain.begin(), on_domain.end());
      Process monitor(m, scratch.dir / "monitor.out");
      EXPECT_NE(monitor.wait(60s), 0) << read_file(scratch.dir / "monitor.out");
      EXPECT_NE(read_file(scratch.dir / "monitor.out").find("(0 status writers matched)"), std::string::npos)
          << "a certificate of another CA saw the run:\n"
          << read_file(scratch.dir / "monitor.out");
      asked_the_other_ca = true;
    }
  }
  const int code = train.wait(180s);
  const std::string out = read_file((scratch.dir / "train.out").string());
  ASSERT_EQ(code, 0) << out;
  EXPECT_TRUE(asked_the_other_ca) << out;
  const auto [steps, success] = last_row(run_dir / "progress.csv");
  EXPECT_GE(steps, 10000) << out << node_logs(run_dir);  // a run without rows: where it lost weights or evals
  EXPECT_GE(recent_test_success(run_dir / "progress.csv"), 0.8) << out;
  EXPECT_EQ(reader->matched_writers(), 0) << "an unsecured reader matched the run's batch writer";
  EXPECT_EQ(writer->weights_readers(), 0) << "the run's actors matched an unsecured weights writer";
  std::printf(
      "%s, secured: the run ended at %lld env steps, test success %.2f; no outsider matched (%d forged "
      "weights unread, another CA's monitor saw no node, an actor certificate may not write weights)\n",
      vendor.c_str(), steps, success, forged);
}

TEST(Outsider, AStalledBatchReaderDoesNotStallTheRunWithFastDds) {
  expect_a_stalled_batch_reader_does_not_stall_the_run("fastdds", 124);
}
TEST(Outsider, AStalledBatchReaderDoesNotStallTheRunWithCycloneDds) {
  expect_a_stalled_batch_reader_does_not_stall_the_run("cyclonedds", 125);
}
TEST(Outsider, ForgedMessagesWithoutTheRunIdChangeNothingWithFastDds) {
  expect_a_forging_outsider_changes_nothing("fastdds", 124);
}
TEST(Outsider, ForgedMessagesWithoutTheRunIdChangeNothingWithCycloneDds) {
  expect_a_forging_outsider_changes_nothing("cyclonedds", 125);
}
TEST(Outsider, WeightsFromAWriterOtherThanTheLearnersAreRefusedWithFastDds) {
  expect_weights_of_another_writer_to_be_refused("fastdds", 128);
}
TEST(Outsider, WeightsFromAWriterOtherThanTheLearnersAreRefusedWithCycloneDds) {
  expect_weights_of_another_writer_to_be_refused("cyclonedds", 129);
}
TEST(Outsider, ForgedControlMessagesWithTheRunIdChangeNothingWithFastDds) {
  expect_forged_control_messages_with_the_run_id_to_change_nothing("fastdds", 173);
}
TEST(Outsider, ForgedControlMessagesWithTheRunIdChangeNothingWithCycloneDds) {
  expect_forged_control_messages_with_the_run_id_to_change_nothing("cyclonedds", 174);
}
TEST(Outsider, ASecuredRunKeepsOutEveryoneWithoutItsCertificatesWithFastDds) {
  expect_a_secured_run_keeps_everyone_else_out("fastdds", 126);
}
TEST(Outsider, ASecuredRunKeepsOutEveryoneWithoutItsCertificatesWithCycloneDds) {
  expect_a_secured_run_keeps_everyone_else_out("cyclonedds", 127);
}

}  // namespace
