// The loop watchdog with real threads and short periods: a loop that keeps coming round is left
// alone, one that stops is reported once after the timeout, and a stopped process (the watchdog's
// own ticks late) is not mistaken for a hung loop.
#include "tdaher/nodes/loop_watchdog.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

using tdaher::nodes::LoopWatchdog;
using namespace std::chrono_literals;

TEST(LoopWatchdog, ALoopThatComesRoundIsLeftAlone) {
  std::atomic<int> calls{0};
  LoopWatchdog dog(
      200ms, [&](double) { ++calls; }, 20ms);
  for (const auto end = LoopWatchdog::Clock::now() + 600ms; LoopWatchdog::Clock::now() < end;) {
    dog.beat();
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(calls.load(), 0);
}

TEST(LoopWatchdog, ALoopThatStopsComingRoundIsReportedOnceAfterTheTimeout) {
  std::atomic<int> calls{0};
  std::atomic<double> reported{0};
  const auto start = LoopWatchdog::Clock::now();
  std::atomic<double> after{0};
  {
    LoopWatchdog dog(
        300ms,
        [&](double still) {
          ++calls;
          reported = still;
          after = std::chrono::duration<double>(LoopWatchdog::Clock::now() - start).count();
        },
        50ms);
    dog.beat();
    std::this_thread::sleep_for(1500ms);  // the loop "hangs"
  }
  EXPECT_EQ(calls.load(), 1);
  EXPECT_GE(reported.load(), 0.3);
  EXPECT_GE(after.load(), 0.3);
  EXPECT_LT(after.load(), 1.4);
}

// The process stopped for longer than the timeout (SIGSTOP, SIGCONT) while its loop was fine: a
// child that beats every 10 ms exits 0 unless its watchdog fires (exit 3).
TEST(LoopWatchdog, AStoppedProcessIsNotAHungLoop) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    LoopWatchdog dog(
        300ms, [](double) { ::_exit(3); }, 20ms);
    for (const auto end = LoopWatchdog::Clock::now() + 1500ms; LoopWatchdog::Clock::now() < end;) {
      dog.beat();
      std::this_thread::sleep_for(10ms);
    }
    ::_exit(0);
  }
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(::kill(child, SIGSTOP), 0);
  std::this_thread::sleep_for(800ms);  // well past the timeout
  ASSERT_EQ(::kill(child, SIGCONT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
