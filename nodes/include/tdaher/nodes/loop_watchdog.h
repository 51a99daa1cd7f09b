// A thread that watches another thread's loop come round (beat()) and calls `hung` once that loop
// has not come round for `timeout`: the way out of a call that never returns (a DDS vendor's
// reader stuck on a dead writer's shared memory holds the actor's control loop inside take()).
// Time this process was stopped (SIGSTOP, or starved of the CPU for a whole period) is not held
// against the loop: a watchdog tick more than 3 periods after the last one starts the count again.
// DDS-free; `hung` runs on the watchdog's thread (the actor's _exit()s).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>

namespace tdaher::nodes {

class LoopWatchdog {
 public:
  using Clock = std::chrono::steady_clock;
  // Calls hung(seconds the loop has not come round) at most once. period: how often it looks.
  LoopWatchdog(Clock::duration timeout, std::function<void(double)> hung,
               Clock::duration period = std::chrono::seconds(1));
  ~LoopWatchdog();  // stops and joins the thread
  LoopWatchdog(const LoopWatchdog&) = delete;
  LoopWatchdog& operator=(const LoopWatchdog&) = delete;

  // The watched loop came round.
  void beat() { beats_.fetch_add(1, std::memory_order_relaxed); }

 private:
  void watch();

  const Clock::duration timeout_, period_;
  const std::function<void(double)> hung_;
  std::atomic<std::uint64_t> beats_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;  // guarded by mu_
  std::thread thread_;     // last: started once the members above exist
};

}  // namespace tdaher::nodes
