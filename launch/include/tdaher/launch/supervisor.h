// Runs a set of child processes on this machine and keeps them running: a child marked
// `restart` is started again when it dies (and counted); when a child marked `essential` ends,
// or on SIGINT/SIGTERM, every child gets SIGTERM, then SIGKILL after a grace period. A child
// that is both ends the run when it exits 0 and is restarted when it fails (non-zero, signal). Children
// get SIGTERM themselves if the supervisor dies (PR_SET_PDEATHSIG), so none outlives it.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace tdaher::launch {

struct ChildSpec {
  std::string name;                            // for logs and counts, e.g. "actor-3"
  std::vector<std::string> argv;               // argv[0] is the program (searched in PATH if it has no '/')
  std::string log_path;                        // stdout and stderr go here (appended); empty: inherit ours
  bool restart = false;                        // start it again whenever it exits (essential too: when it fails)
  bool essential = false;                      // its end ends the whole run (with restart: its exit 0)
  std::vector<std::string> restart_argv = {};  // argv of restarts (e.g. with --resume); empty: argv
  std::vector<std::string> env_defaults = {};  // NAME=VALUE put in its environment unless ours has NAME
};

struct ChildState {
  pid_t pid = -1;  // -1 while not running
  int restarts = 0;
  int last_status = 0;       // waitpid status of its last exit
  int startup_failures = 0;  // failures in a row, each within startup_window of its start
  std::chrono::steady_clock::time_point started{};
  std::uintmax_t log_start = 0;  // the log's size at its last start: what that start wrote follows
  std::vector<std::chrono::steady_clock::time_point> recent_restarts;  // within restart_window
};

struct SupervisorOptions {
  std::chrono::milliseconds poll{50};
  std::chrono::milliseconds restart_delay{200};
  std::chrono::milliseconds stop_grace{5000};  // SIGTERM -> SIGKILL
  // A child that fails within startup_window of its start failed at start-up; a restart cannot
  // mend what makes a child fail that way (a bad config, a name DDS refuses), so after
  // max_startup_failures of them in a row the run ends with the child's last log lines.
  std::chrono::milliseconds startup_window{5000};
  int max_startup_failures = 3;
  // Restart budget per child: a restart that would be the (max_restarts + 1)-th within
  // restart_window ends the run instead (a child dying mid-run again and again).
  int max_restarts = 20;
  std::chrono::milliseconds restart_window{60000};
};

// Every child gets this environment variable: how many times the supervisor restarted it (0 at
// its first start), for its status reports.
inline constexpr const char* kRestartsVariable = "TDAHER_RESTARTS";

// A child that exits with this code has found that going on is pointless (e.g. the learner after
// too many non-finite batches in a row): it is not restarted, and the run ends with its message.
// 70 is sysexits.h's EX_SOFTWARE.
inline constexpr int kExitStopRun = 70;

// "exit code 3" or "signal 9 (Killed)" for a waitpid status.
std::string describe_status(int status);

class Supervisor {
 public:
  explicit Supervisor(std::vector<ChildSpec> children, SupervisorOptions options = {});
  ~Supervisor();  // stops whatever still runs
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Starts every child; throws std::runtime_error naming the child whose start failed.
  void start();
  // Supervises until an essential child ends, a signal arrives, a child fails at start-up
  // max_startup_failures times in a row or exceeds its restart budget, or `should_stop()`
  // (polled) returns true; then stops every child. Returns the essential child's exit code (0 for
  // a stop by signal or by should_stop), or 1 for a child given up on (failure()).
  int run(const std::function<bool()>& should_stop = {});
  // SIGTERM to all, SIGKILL to what is left after the grace period, reaped.
  void stop_all();

  const std::vector<ChildSpec>& children() const { return children_; }
  const ChildState& state(std::size_t i) const { return states_[i]; }
  // Why run() gave up on a child ("" if it did not): its name, how it failed, its log's last lines.
  const std::string& failure() const { return failure_; }
  // Installs SIGINT/SIGTERM handlers that make run() stop (idempotent).
  static void handle_signals();
  static bool signalled();

 private:
  void launch(std::size_t i);
  // Restarts child i after a failure, or returns false (failure_ set) when it is given up on.
  bool restart_or_give_up(std::size_t i, int status);
  std::vector<ChildSpec> children_;
  std::vector<ChildState> states_;
  SupervisorOptions options_;
  std::string failure_;
};

}  // namespace tdaher::launch
