// Which writer of a topic speaks for the role that may write it (issue 35). The run instance id
// travels in clear, so a participant that copied it passes every check on a message's content;
// what it cannot copy is the writer. Each node binds a control topic to the first writer whose
// messages pass its other checks, and refuses any other writer's while that one lives. When the
// bound writer is gone (its process ended, or crashed: not alive one liveliness lease later), a
// writer succeeds it only if its first message came after the bound one's last sign of life
// less one lease: a restarted node's new writer takes over, a writer that was there all along
// (an outsider that waited for the lease to lapse) never does.
//
// DDS-free but for the writer id: `alive` is the reader's writer_alive, `now` is passed in, so
// the rule is tested without processes. Not thread-safe: one per reader, used by its thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "tdaher/dds/dds.h"

namespace tdaher::nodes {

class SenderBinding {
 public:
  using Clock = std::chrono::steady_clock;
  using Alive = std::function<bool(dds::WriterId)>;
  enum class Verdict {
    kBound,      // from the bound writer (or the first writer, now bound)
    kSuccessor,  // from a writer that has just succeeded a bound writer that is gone
    kOther,      // from another writer: drop it (why() says so)
  };

  // `role` names the writer in why() ("replay", "learner", "actor 3"); `lease` is the topic's
  // liveliness lease (dds::kControlLivelinessLease).
  SenderBinding(std::string role, Alive alive, Clock::duration lease = dds::kControlLivelinessLease);

  // The verdict on a message from `from` that passed every other check.
  Verdict judge(dds::WriterId from, Clock::time_point now = Clock::now());
  // "from a writer other than the replay's", for the log line of a refused message.
  std::string why() const { return "from a writer other than the " + role_ + "'s"; }

  // Whether the bound writer is alive now (if so, that is its last sign of life).
  bool bound_alive(Clock::time_point now = Clock::now());
  // Whether `candidate` may succeed the bound writer, which is gone: it is alive and first wrote
  // after the bound writer's last sign of life less one lease. Records when it was first seen.
  bool may_succeed(dds::WriterId candidate, Clock::time_point now = Clock::now());
  // Binds `writer` (a successor the caller accepted, e.g. kept-aside weights adopted later).
  void bind(dds::WriterId writer, Clock::time_point now = Clock::now());
  // When `writer`'s first message was judged (recorded now if it was not yet).
  Clock::time_point first_seen(dds::WriterId writer, Clock::time_point now = Clock::now());

  // judge() in a node's loop: a refused message is counted in `refused` and, the first 10 of
  // this binding when `log`, named on stderr ("learner: dropped a batch from a writer other than the replay's");
  // a successor is named too. True: use the message.
  bool admit(dds::WriterId from, std::atomic<std::int64_t>& refused, const char* node, const char* what, bool log);
  // Counts a message judge() refused in `refused`, naming the first 10 of this binding on stderr when `log`.
  void refuse(std::atomic<std::int64_t>& refused, const char* node, const char* what, bool log);

  const std::optional<dds::WriterId>& bound() const { return bound_; }
  Clock::time_point bound_seen_alive() const { return bound_seen_alive_; }

 private:
  std::string role_;
  Alive alive_;
  Clock::duration lease_;
  std::optional<dds::WriterId> bound_;
  int refusals_named_ = 0;
  Clock::time_point bound_seen_alive_{};
  // When each other writer's first message came, for 16 writers (first_seen says which go), so
  // that a flood of new writers cannot grow it.
  std::map<dds::WriterId, Clock::time_point> others_first_seen_;
};

// One binding per key, made on first use: eval results, whose sender is bound per actor id.
// Keys are checked by the caller (an actor id of the run), so the map stays small.
class SenderBindings {
 public:
  SenderBindings(std::string role, SenderBinding::Alive alive) : role_(std::move(role)), alive_(std::move(alive)) {}
  SenderBinding& operator[](std::uint32_t key) {
    return bindings_.try_emplace(key, role_ + " " + std::to_string(key), alive_).first->second;
  }

 private:
  std::string role_;
  SenderBinding::Alive alive_;
  std::map<std::uint32_t, SenderBinding> bindings_;
};

}  // namespace tdaher::nodes
