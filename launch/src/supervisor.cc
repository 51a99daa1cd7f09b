#include "tdaher/launch/supervisor.h"

#include "tdaher/launch/stop_signals.h"

#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace tdaher::launch {
namespace {

// The last `n` non-empty lines that a log file got from byte `from` on, indented; "" when none.
std::string tail_of(const std::string& path, std::uintmax_t from, std::size_t n) {
  std::ifstream in(path);
  in.seekg(static_cast<std::streamoff>(from));
  std::deque<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    lines.push_back(std::move(line));
    if (lines.size() > n) lines.pop_front();
  }
  std::string out;
  for (const std::string& line : lines) out += "  " + line + "\n";
  return out;
}

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return "signal " + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
  }
  return "wait status " + std::to_string(status);
}

void Supervisor::handle_signals() { stop_on_signals(); }

bool Supervisor::signalled() { return stop_requested().load(); }

Supervisor::Supervisor(std::vector<ChildSpec> children, SupervisorOptions options)
    : children_(std::move(children)), states_(children_.size()), options_(options) {
  for (const ChildSpec& c : children_) {
    if (c.argv.empty()) throw std::invalid_argument("supervisor: child '" + c.name + "' has no command");
  }
}

Supervisor::~Supervisor() { stop_all(); }

void Supervisor::launch(std::size_t i) {
  const ChildSpec& c = children_[i];
  // build argv before fork: the child may only call async-signal-safe functions
  std::vector<char*> argv;
  const auto& args = states_[i].restarts > 0 && !c.restart_argv.empty() ? c.restart_argv : c.argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The child's environment: ours, with TDAHER_RESTARTS = how often this child was restarted.
  const std::string restarts = std::string(kRestartsVariable) + "=" + std::to_string(states_[i].restarts);
  std::vector<char*> envp;
  const std::size_t name_len = std::strlen(kRestartsVariable) + 1;  // "TDAHER_RESTARTS="
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, restarts.c_str(), name_len) != 0) envp.push_back(*e);
  }
  envp.push_back(const_cast<char*>(restarts.c_str()));
  for (const std::string& kv : c.env_defaults) {
    const std::string name = kv.substr(0, kv.find('='));
    if (std::getenv(name.c_str()) == nullptr) envp.push_back(const_cast<char*>(kv.c_str()));
  }
  envp.push_back(nullptr);
  int log_fd = -1;
  std::error_code ec;
  states_[i].log_start = c.log_path.empty() ? 0 : std::filesystem::file_size(c.log_path, ec);
  if (ec) states_[i].log_start = 0;
  if (!c.log_path.empty()) {
    log_fd = ::open(c.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) throw std::runtime_error("supervisor: cannot open log " + c.log_path + ": " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("supervisor: fork for '" + c.name + "' failed: " + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);  // the supervisor died between fork and prctl
    if (log_fd >= 0) {
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
    }
    ::execvpe(argv[0], argv.data(), envp.data());
    const char msg[] = "supervisor: exec failed\n";
    (void)!::write(STDERR_FILENO, msg, sizeof(msg) - 1);
    ::_exit(127);
  }
  if (log_fd >= 0) ::close(log_fd);
  states_[i].pid = pid;
  states_[i].started = std::chrono::steady_clock::now();
}

bool Supervisor::restart_or_give_up(std::size_t i, int status) {
  const ChildSpec& c = children_[i];
  ChildState& s = states_[i];
  const auto now = std::chrono::steady_clock::now();
  const bool failed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
  const auto lived = now - s.started;
  s.startup_failures = failed && lived < options_.startup_window ? s.startup_failures + 1 : 0;
  std::erase_if(s.recent_restarts, [&](auto t) { return now - t >= options_.restart_window; });
  char why[256] = {};
  if (WIFEXITED(status) && WEXITSTATUS(status) == kExitStopRun) {
    std::snprintf(why, sizeof why, "%s stopped the run (exit code %d: not to be restarted)", c.name.c_str(),
                  kExitStopRun);
  } else if (s.startup_failures >= options_.max_startup_failures) {
    std::snprintf(why, sizeof why, "%s failed at start-up %d times in a row (%s, %.1f s after its start)",
                  c.name.c_str(), s.startup_failures, describe_status(status).c_str(), seconds(lived));
  } else if (static_cast<int>(s.recent_restarts.size()) >= options_.max_restarts) {
    std::snprintf(why, sizeof why, "%s died %d times within %.3g s (last: %s)", c.name.c_str(),
                  options_.max_restarts + 1, seconds(options_.restart_window), describe_status(status).c_str());
  }
  if (why[0] != '\0') {
    failure_ = why;
    if (const std::string tail = c.log_path.empty() ? "" : tail_of(c.log_path, s.log_start, 8); !tail.empty()) {
      failure_ += "; the end of " + c.log_path + ":\n" + tail;
    }
    std::fprintf(stderr, "supervisor: giving up: %s\n", failure_.c_str());
    return false;
  }
  s.recent_restarts.push_back(now);
  ++s.restarts;
  std::fprintf(stderr,
               "supervisor: %s restarted (restarts: %d): it exited (%s) %.1f s after its start; %zu of %d restarts "
               "allowed within %.3g s\n",
               c.name.c_str(), s.restarts, describe_status(status).c_str(), seconds(lived), s.recent_restarts.size(),
               options_.max_restarts, seconds(options_.restart_window));
  std::this_thread::sleep_for(options_.restart_delay);
  launch(i);
  return true;
}

void Supervisor::start() {
  for (std::size_t i = 0; i < children_.size(); ++i) launch(i);
}

int Supervisor::run(const std::function<bool()>& should_stop) {
  int result = 0;
  bool finished = false;
  while (!finished && !signalled() && !(should_stop && should_stop())) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      std::this_thread::sleep_for(options_.poll);
      continue;
    }
    for (std::size_t i = 0; i < children_.size(); ++i) {
      if (states_[i].pid != pid) continue;
      ChildState& s = states_[i];
      s.pid = -1;
      s.last_status = status;
      const ChildSpec& c = children_[i];
      const bool failed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
      if (c.essential && !(c.restart && failed)) {
        result = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        finished = true;
      } else if (c.restart && !restart_or_give_up(i, status)) {
        result = 1;
        finished = true;
      }
    }
  }
  stop_all();
  return result;
}

void Supervisor::stop_all() {
  for (const ChildState& s : states_) {
    if (s.pid > 0) ::kill(s.pid, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + options_.stop_grace;
  for (;;) {
    bool any = false;
    for (ChildState& s : states_) {
      if (s.pid <= 0) continue;
      int status = 0;
      if (::waitpid(s.pid, &status, WNOHANG) == s.pid) {
        s.pid = -1;
        s.last_status = status;
      } else {
        any = true;
      }
    }
    if (!any) return;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (ChildState& s : states_) {
    if (s.pid <= 0) continue;
    ::kill(s.pid, SIGKILL);
    int status = 0;
    ::waitpid(s.pid, &status, 0);
    s.pid = -1;
    s.last_status = status;
  }
}

}  // namespace tdaher::launch
