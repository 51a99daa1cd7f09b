#include "tdaher/nodes/loop_watchdog.h"

#include <utility>

namespace tdaher::nodes {

LoopWatchdog::LoopWatchdog(Clock::duration timeout, std::function<void(double)> hung, Clock::duration period)
    : timeout_(timeout), period_(period), hung_(std::move(hung)), thread_([this] { watch(); }) {}

LoopWatchdog::~LoopWatchdog() {
  {
    const std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void LoopWatchdog::watch() {
  std::uint64_t seen = beats_.load(std::memory_order_relaxed);
  Clock::duration still{0};  // how long the loop has not come round, while this thread ran on time
  Clock::time_point last = Clock::now();
  std::unique_lock<std::mutex> lock(mu_);
  while (!cv_.wait_for(lock, period_, [this] { return stopping_; })) {
    const Clock::time_point now = Clock::now();
    const Clock::duration step = now - last;
    last = now;
    const std::uint64_t beats = beats_.load(std::memory_order_relaxed);
    if (beats != seen || step > 3 * period_) {  // it came round, or this process was stopped
      seen = beats;
      still = Clock::duration{0};
      continue;
    }
    still += step;
    if (still >= timeout_) {
      hung_(std::chrono::duration<double>(still).count());
      return;
    }
  }
}

}  // namespace tdaher::nodes
