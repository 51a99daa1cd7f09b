#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include <unistd.h>

#include "tdaher/launch/supervisor.h"

namespace tdaher::launch {
namespace {

using namespace std::chrono_literals;

// Running, and not a zombie waiting for whoever adopted it to reap it.
bool alive(pid_t pid) {
  if (pid <= 0 || ::kill(pid, 0) != 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, comm, state;
  stat >> pid_field >> comm >> state;
  return state != "Z";
}

TEST(SupervisorTest, RestartsADeadChildAndEndsWithTheEssentialOne) {
  Supervisor sup({{"worker", {"sleep", "30"}, "", /*restart=*/true, /*essential=*/false},
                  {"main", {"sh", "-c", "sleep 1; exit 3"}, "", false, /*essential=*/true}},
                 {.poll = 10ms, .restart_delay = 10ms, .stop_grace = 2000ms, .max_restarts = 5});
  sup.start();
  const pid_t first = sup.state(0).pid;
  ASSERT_TRUE(alive(first));
  ::kill(first, SIGKILL);  // a dead actor
  const int code = sup.run();
  EXPECT_EQ(code, 3);  // the essential child's exit code
  EXPECT_EQ(sup.state(0).restarts, 1);
  EXPECT_FALSE(alive(first));
  EXPECT_EQ(sup.state(0).pid, -1);  // stopped and reaped: no orphans
}

// A learner: restarted (with its restart argv, e.g. --resume) when it fails; its exit 0 ends the run.
TEST(SupervisorTest, RestartsAFailedEssentialChildWithItsRestartArgvAndEndsOnItsSuccess) {
  const std::string mark = ::testing::TempDir() + "supervisor_restart_" + std::to_string(::getpid());
  std::remove(mark.c_str());
  ChildSpec learner{"learner", {"sh", "-c", "touch " + mark + "; exit 3"}, "", /*restart=*/true, /*essential=*/true};
  learner.restart_argv = {"sh", "-c", "test -f " + mark + " && exit 0; exit 4"};
  Supervisor sup({learner, {"actor", {"sleep", "30"}, "", true, false}},
                 {.poll = 10ms, .restart_delay = 10ms, .stop_grace = 2000ms, .max_restarts = 5});
  sup.start();
  const int code = sup.run();
  EXPECT_EQ(code, 0);                   // the restarted run's success, not the first failure
  EXPECT_EQ(sup.state(0).restarts, 1);  // once: restart_argv found the mark and exited 0
  EXPECT_EQ(sup.state(1).pid, -1);      // and everything else was stopped
  std::remove(mark.c_str());
}

TEST(SupervisorTest, StopsEveryChildOnRequestEscalatingToSigkill) {
  // a child that ignores SIGTERM gets SIGKILL after the grace period
  Supervisor sup({{"stubborn", {"sh", "-c", "trap '' TERM; sleep 30"}, "", false, false},
                  {"polite", {"sleep", "30"}, "", false, false}},
                 {.poll = 10ms, .restart_delay = 10ms, .stop_grace = 300ms, .max_restarts = 5});
  sup.start();
  const pid_t a = sup.state(0).pid, b = sup.state(1).pid;
  std::this_thread::sleep_for(100ms);
  const auto t0 = std::chrono::steady_clock::now();
  const int code = sup.run([] { return true; });
  EXPECT_EQ(code, 0);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_FALSE(alive(a));
  EXPECT_FALSE(alive(b));
}

// Mid-run deaths (each after the start-up window) are restarted up to the budget per window.
TEST(SupervisorTest, GivesUpOnAChildThatKeepsDyingPastItsRestartBudget) {
  Supervisor sup({{"crasher", {"sh", "-c", "sleep 0.05; exit 1"}, "", true, false}}, {.poll = 5ms,
                                                                                      .restart_delay = 5ms,
                                                                                      .stop_grace = 500ms,
                                                                                      .startup_window = 10ms,
                                                                                      .max_restarts = 3,
                                                                                      .restart_window = 60000ms});
  sup.start();
  EXPECT_EQ(sup.run(), 1);
  EXPECT_EQ(sup.state(0).restarts, 3);
  EXPECT_EQ(sup.state(0).startup_failures, 0);
  EXPECT_NE(sup.failure().find("crasher died 4 times within 60 s (last: exit code 1)"), std::string::npos)
      << sup.failure();
}

// The budget is per window: deaths spread wider than the window are restarted on and on, until
// the essential child ends the run.
TEST(SupervisorTest, RestartBudgetIsPerTimeWindow) {
  Supervisor sup({{"crasher", {"sh", "-c", "sleep 0.05; exit 1"}, "", true, false},
                  {"main", {"sh", "-c", "sleep 1.5"}, "", false, true}},
                 {.poll = 5ms,
                  .restart_delay = 100ms,
                  .stop_grace = 500ms,
                  .startup_window = 10ms,
                  .max_restarts = 2,
                  .restart_window = 150ms});
  sup.start();
  EXPECT_EQ(sup.run(), 0);  // main's exit, not a give-up
  EXPECT_GT(sup.state(0).restarts, 4);
  EXPECT_EQ(sup.failure(), "");
}

// A child that fails the same way at every start (a bad config, a name DDS refuses) ends the run
// after max_startup_failures tries, with its last log lines in the failure, even if its restart
// budget is far from spent.
TEST(SupervisorTest, AChildFailingAtStartUpEndsTheRunWithItsError) {
  const std::string log = ::testing::TempDir() + "supervisor_startup_" + std::to_string(::getpid()) + ".log";
  std::remove(log.c_str());
  Supervisor sup(
      {{"replay", {"sh", "-c", "echo 'replay: error: cannot create topic x'; exit 1"}, log, true, true},
       {"actor", {"sleep", "30"}, "", true, false}},
      {.poll = 5ms, .restart_delay = 5ms, .stop_grace = 500ms, .max_startup_failures = 3, .max_restarts = 100});
  sup.start();
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(sup.run(), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_EQ(sup.state(0).restarts, 2);  // started 3 times
  EXPECT_EQ(sup.state(1).pid, -1);      // the others stopped
  const std::string& why = sup.failure();
  EXPECT_NE(why.find("replay failed at start-up 3 times in a row (exit code 1"), std::string::npos) << why;
  EXPECT_NE(why.find("replay: error: cannot create topic x"), std::string::npos) << why;
  std::remove(log.c_str());
}

// A child that outlives the start-up window clears its count: a later failure is a mid-run death.
TEST(SupervisorTest, AChildThatStartedWellIsNotAStartUpFailure) {
  const std::string mark = ::testing::TempDir() + "supervisor_started_" + std::to_string(::getpid());
  std::remove(mark.c_str());
  // fails fast twice, then runs past the window and fails, then fails fast twice more, then
  // succeeds: never 3 start-up failures in a row
  const std::string script = "n=$(cat " + mark + " 2>/dev/null || echo 0); echo $((n+1)) > " + mark +
                             "; case $n in 2) sleep 0.3; exit 1;; 5) exit 0;; *) exit 1;; esac";
  Supervisor sup(
      {{"learner", {"sh", "-c", script}, "", true, true}},
      {.poll = 5ms, .restart_delay = 5ms, .stop_grace = 500ms, .startup_window = 200ms, .max_startup_failures = 3});
  sup.start();
  EXPECT_EQ(sup.run(), 0);
  EXPECT_EQ(sup.state(0).restarts, 5);
  EXPECT_EQ(sup.failure(), "");
  std::remove(mark.c_str());
}

// kExitStopRun is a child's own verdict that going on is pointless: no restart, whatever the
// budgets, and the run ends with the child's last lines.
TEST(SupervisorTest, AChildExitingWithStopRunIsNotRestarted) {
  const std::string log = ::testing::TempDir() + "supervisor_stop_" + std::to_string(::getpid()) + ".log";
  std::remove(log.c_str());
  Supervisor sup(
      {{"learner",
        {"sh", "-c",
         "sleep 0.3; echo 'learner: stopping the run: 100 batches in a row'; exit " + std::to_string(kExitStopRun)},
        log,
        true,
        true},
       {"actor", {"sleep", "30"}, "", true, false}},
      {.poll = 5ms,
       .restart_delay = 5ms,
       .stop_grace = 500ms,
       .startup_window = 100ms,
       .max_startup_failures = 3,
       .max_restarts = 100});
  sup.start();
  EXPECT_EQ(sup.run(), 1);
  EXPECT_EQ(sup.state(0).restarts, 0);
  EXPECT_EQ(sup.state(1).pid, -1);
  const std::string& why = sup.failure();
  EXPECT_NE(why.find("learner stopped the run (exit code 70: not to be restarted)"), std::string::npos) << why;
  EXPECT_NE(why.find("learner: stopping the run: 100 batches in a row"), std::string::npos) << why;
  std::remove(log.c_str());
}

TEST(SupervisorTest, DescribesExitStatuses) {
  EXPECT_EQ(describe_status(3 << 8), "exit code 3");
  EXPECT_EQ(describe_status(SIGKILL), "signal 9 (Killed)");
}

// Runs `child`, an essential child that exits 0, to its end with its output in a log of its own,
// and returns that log's first line.
std::string first_line_of_run(ChildSpec child) {
  child.log_path = "/tmp/tdaher_supervisor_test_" + std::to_string(::getpid()) + "_" + child.name + ".log";
  Supervisor sup({child}, {.poll = 5ms});
  sup.start();
  EXPECT_EQ(sup.run(), 0);
  std::ifstream in(child.log_path);
  std::string line;
  std::getline(in, line);
  std::remove(child.log_path.c_str());
  return line;
}

TEST(SupervisorTest, WritesChildOutputToItsLog) {
  EXPECT_EQ(first_line_of_run({"echo", {"sh", "-c", "echo hello from the child"}, "", false, true}),
            "hello from the child");
}

// env_defaults fill a variable the supervisor's environment lacks and leave one it has.
TEST(SupervisorTest, EnvDefaultsFillOnlyWhatOurEnvironmentLacks) {
  ::unsetenv("TDAHER_TEST_UNSET");
  ::setenv("TDAHER_TEST_SET", "ours", 1);
  ChildSpec child{"env", {"sh", "-c", "echo \"$TDAHER_TEST_UNSET $TDAHER_TEST_SET\""}, "", false, true};
  child.env_defaults = {"TDAHER_TEST_UNSET=default", "TDAHER_TEST_SET=default"};
  EXPECT_EQ(first_line_of_run(child), "default ours");
  ::unsetenv("TDAHER_TEST_SET");
}

TEST(SupervisorTest, ChildrenDieWithTheSupervisor) {
  // a supervisor process that is SIGKILLed takes its children with it (PR_SET_PDEATHSIG)
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t sup_pid = ::fork();
  if (sup_pid == 0) {
    Supervisor sup({{"child", {"sleep", "30"}, "", false, false}});
    sup.start();
    const pid_t child = sup.state(0).pid;
    (void)!::write(pipe_fds[1], &child, sizeof(child));
    for (;;) ::pause();
  }
  pid_t child = -1;
  ASSERT_EQ(::read(pipe_fds[0], &child, sizeof(child)), static_cast<ssize_t>(sizeof(child)));
  ASSERT_TRUE(alive(child));
  ::kill(sup_pid, SIGKILL);
  ::waitpid(sup_pid, nullptr, 0);
  for (int i = 0; i < 200 && alive(child); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(alive(child));
  ::close(pipe_fds[0]);
  ::close(pipe_fds[1]);
}

}  // namespace
}  // namespace tdaher::launch
