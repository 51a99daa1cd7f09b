// The tdaher binary as the end-to-end node tests run it: one process with its output in a log
// file, a scratch folder (and the domain's Fast DDS leftovers) removed at the end, and the rows of
// the progress.csv it writes.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds_test_util.h"
#include "node_test_util.h"

extern char** environ;

namespace tdaher::nodes::test {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// One tdaher process, stdout and stderr to `log`, in `cwd` if given; killed (SIGTERM, then
// SIGKILL) if still running when destroyed.
class Process {
 public:
  Process(const std::vector<std::string>& args, const fs::path& log, const fs::path& cwd = {}) {
    std::vector<char*> argv;
    std::vector<std::string> all = {TDAHER_BINARY};
    all.insert(all.end(), args.begin(), args.end());
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
    if (posix_spawn(&pid_, TDAHER_BINARY, &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Process() {
    if (pid_ <= 0 || exited_) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 100 && !poll(); ++i) std::this_thread::sleep_for(50ms);
    if (!exited_) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  bool started() const { return pid_ > 0; }
  bool running() { return pid_ > 0 && !poll(); }
  pid_t pid() const { return pid_; }
  // Waits up to `timeout` (scaled: dds_test_util.h); the exit code, or -1 when it is still
  // running (or was signalled).
  int wait(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(timeout);
    while (!poll() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(50ms);
    return exited_ && WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

 private:
  bool poll() {
    if (!exited_ && waitpid(pid_, &status_, WNOHANG) == pid_) exited_ = true;
    return exited_;
  }
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false;
};

// A scratch folder removed at the end, with the domain's Fast DDS leftovers.
struct Scratch {
  fs::path dir;
  int domain;
  Scratch(const std::string& name, int domain_id)
      : dir(fs::temp_directory_path() / tdaher::dds::test::unique_run(name)), domain(domain_id) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() {
    tdaher::dds::test::remove_leftover_shm(domain);
    fs::remove_all(dir);
  }
};

// The comma-separated fields of one progress.csv row.
inline std::vector<std::string> csv_fields(const std::string& row) {
  std::vector<std::string> fields;
  std::istringstream in(row);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  return fields;
}

// progress.csv without its wall_s column (the only one that depends on the machine).
inline std::vector<std::string> rows_without_wall_time(const fs::path& csv) {
  std::vector<std::string> rows;
  std::istringstream in(read_file(csv.string()));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::vector<std::string> cols = csv_fields(line);
    if (cols.size() > 4) cols.erase(cols.begin() + 4);
    std::string joined;
    for (const auto& c : cols) joined += (joined.empty() ? "" : ",") + c;
    rows.push_back(joined);
  }
  return rows;
}

// The last progress row's (env_steps, test_success_rate), wall_s removed.
inline std::pair<long long, double> last_row(const fs::path& csv) {
  const auto rows = rows_without_wall_time(csv);
  if (rows.size() < 2) return {-1, -1};
  const auto f = csv_fields(rows.back());
  return {std::stoll(f.at(1)), std::stod(f.at(4))};
}

// The last `lines` lines of each node log in RUN_DIR/logs, headed by their names: what a failed
// run's message shows of where it broke.
inline std::string node_logs(const fs::path& run_dir, std::size_t lines = 40) {
  std::string all;
  if (!fs::is_directory(run_dir / "logs")) return "(no logs folder in " + run_dir.string() + ")\n";
  std::vector<fs::path> logs;
  for (const auto& e : fs::directory_iterator(run_dir / "logs")) logs.push_back(e.path());
  std::sort(logs.begin(), logs.end());
  for (const auto& log : logs) {
    std::vector<std::string> text;
    std::istringstream in(read_file(log.string()));
    for (std::string line; std::getline(in, line);) text.push_back(line);
    const std::size_t from = text.size() > lines ? text.size() - lines : 0;
    all += "--- " + log.filename().string() + " (last " + std::to_string(text.size() - from) + " lines)\n";
    for (std::size_t i = from; i < text.size(); ++i) all += text[i] + "\n";
  }
  return all;
}

// The mean test_success_rate of the last n progress rows (fewer if the run has fewer), -1 without
// rows. An async run's last row alone is one round of 10 test episodes on whichever weights the
// actors had: a trained FetchReach policy scores 0.8 in it now and then, an untrained one ~0.1.
inline double recent_test_success(const fs::path& csv, std::size_t n = 3) {
  const auto rows = rows_without_wall_time(csv);
  if (rows.size() < 2) return -1;
  const std::size_t from = rows.size() - std::min(n, rows.size() - 1);
  double sum = 0;
  for (std::size_t i = from; i < rows.size(); ++i) sum += std::stod(csv_fields(rows[i]).at(4));
  return sum / static_cast<double>(rows.size() - from);
}

}  // namespace tdaher::nodes::test
