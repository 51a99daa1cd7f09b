// What the two vendor backends share: each message's QoS (qos_for, from messages.def), topic names, and
// the participant interface that Participant forwards to. Internal to dds/src.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <type_traits>

#include "tdaher/dds/dds.h"

namespace tdaher::dds::detail {

// Vendor-neutral QoS of one topic kind; writers and readers of a topic use the same one so the
// requested/offered checks always pass.
struct QosSpec {
  bool reliable = true;
  bool transient_local = false;  // late joiners get the writer's history (weights)
  bool keep_all = true;
  int depth = 1;                                 // keep-last depth, or for keep-all the resource limit in samples
  std::chrono::milliseconds max_blocking{1000};  // a reliable write waits this long for room
  // MANUAL_BY_TOPIC liveliness with this lease (0: the vendors' AUTOMATIC, infinite one),
  // offered by writers, which a LivelinessAsserter thread asserts every quarter lease, and
  // requested by readers (a writer that offers AUTOMATIC liveliness or a longer lease does not
  // match them). A reader sees the writer of a stopped or crashed process as not alive after about this long,
  // long before that participant's lease (20 s with Fast DDS) unmatches it. Not AUTOMATIC: Fast
  // DDS 2.9 counts any participant's automatic assertion for every automatic writer (eProsima
  // Fast-DDS #4373, fixed in 2.10.x and later), so a restarted learner kept its dead
  // predecessor's writer alive.
  std::chrono::milliseconds liveliness_lease{0};
};

QosSpec qos_for(Kind kind);
std::string make_topic_name(std::string_view run, Kind kind);

// Calls `assert_fn` every quarter of `lease` on a thread of its own until destroyed: a writer's
// manual liveliness that lasts exactly as long as its process runs.
class LivelinessAsserter {
 public:
  LivelinessAsserter(std::chrono::milliseconds lease, std::function<void()> assert_fn)
      : thread_([period = lease / 4, fn = std::move(assert_fn)](std::stop_token stop) {
          std::mutex mu;
          std::condition_variable_any cv;  // only to sleep until the period passes or stop
          std::unique_lock lock(mu);
          while (!stop.stop_requested()) {
            fn();
            cv.wait_for(lock, stop, period, [] { return false; });
          }
        }) {}

 private:
  std::jthread thread_;  // its destructor stops and joins it
};

// One vendor participant. Endpoints hold a shared_ptr to it, so it outlives them.
class ParticipantImpl : public std::enable_shared_from_this<ParticipantImpl> {
 public:
  explicit ParticipantImpl(ParticipantOptions options) : options_(std::move(options)) {}
  virtual ~ParticipantImpl() = default;
  virtual std::unique_ptr<Endpoint> create(Kind kind, bool is_writer) = 0;
  const ParticipantOptions& options() const { return options_; }

 private:
  ParticipantOptions options_;
};

std::shared_ptr<ParticipantImpl> make_fastdds_participant(const ParticipantOptions& options,
                                                          const std::string& profile);
std::shared_ptr<ParticipantImpl> make_cyclone_participant(const ParticipantOptions& options,
                                                          const std::string& profile);

// Calls f(std::type_identity<Msg>{}) for the message struct of `kind`: the one switch over kinds
// each backend needs to instantiate its typed endpoints (messages.def's list).
template <class F> decltype(auto) dispatch(Kind kind, F&& f) {
  switch (kind) {
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  case Kind::k##Type: return f(std::type_identity<Type>{});
#include "tdaher/dds/messages.def"
    // clang-format on
  }
  throw Error("tdaher::dds: unknown message kind " + std::to_string(static_cast<int>(kind)));
}

}  // namespace tdaher::dds::detail
