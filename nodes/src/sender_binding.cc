#include "tdaher/nodes/sender_binding.h"

#include <cstdio>
#include <utility>

namespace tdaher::nodes {

SenderBinding::SenderBinding(std::string role, Alive alive, Clock::duration lease)
    : role_(std::move(role)), alive_(std::move(alive)), lease_(lease) {}

SenderBinding::Verdict SenderBinding::judge(dds::WriterId from, Clock::time_point now) {
  if (!bound_) {
    bind(from, now);
    return Verdict::kBound;
  }
  if (from == *bound_) {
    bound_seen_alive_ = now;
    return Verdict::kBound;
  }
  if (!bound_alive(now) && may_succeed(from, now)) {
    bind(from, now);
    return Verdict::kSuccessor;
  }
  first_seen(from, now);
  return Verdict::kOther;
}

bool SenderBinding::admit(dds::WriterId from, std::atomic<std::int64_t>& refused, const char* node, const char* what,
                          bool log) {
  switch (judge(from)) {
    case Verdict::kBound: return true;
    case Verdict::kSuccessor:
      if (log)
        std::fprintf(stderr, "%s: the %s's writer of %s is gone; following its successor\n", node, role_.c_str(), what);
      return true;
    case Verdict::kOther: break;
  }
  refuse(refused, node, what, log);
  return false;
}

void SenderBinding::refuse(std::atomic<std::int64_t>& refused, const char* node, const char* what, bool log) {
  ++refused;
  if (log && ++refusals_named_ <= 10) std::fprintf(stderr, "%s: dropped %s %s\n", node, what, why().c_str());
}

bool SenderBinding::bound_alive(Clock::time_point now) {
  if (!bound_ || !alive_(*bound_)) return false;
  bound_seen_alive_ = now;
  return true;
}

bool SenderBinding::may_succeed(dds::WriterId candidate, Clock::time_point now) {
  return alive_(candidate) && first_seen(candidate, now) >= bound_seen_alive_ - lease_;
}

void SenderBinding::bind(dds::WriterId writer, Clock::time_point now) {
  bound_ = writer;
  bound_seen_alive_ = now;
  others_first_seen_.erase(writer);
}

SenderBinding::Clock::time_point SenderBinding::first_seen(dds::WriterId writer, Clock::time_point now) {
  // 16 writers are remembered; a new one beyond them replaces the one first seen last, so that a
  // flood of new writers cannot make one that was there all along look new.
  constexpr std::size_t kRemembered = 16;
  const auto [it, added] = others_first_seen_.try_emplace(writer, now);
  if (added && others_first_seen_.size() > kRemembered) {
    auto newest = others_first_seen_.end();
    for (auto o = others_first_seen_.begin(); o != others_first_seen_.end(); ++o) {
      if (o != it && (newest == others_first_seen_.end() || o->second > newest->second)) newest = o;
    }
    others_first_seen_.erase(newest);
  }
  return it->second;
}

}  // namespace tdaher::nodes
