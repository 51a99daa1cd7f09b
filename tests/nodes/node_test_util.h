// Helpers for the node tests: whole files, a process's children, and bounded waits.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_util.h"

namespace tdaher::nodes::test {

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Child pids of `pid` whose command line contains `word` (e.g. " actor ").
inline std::vector<pid_t> children_running(pid_t pid, const std::string& word) {
  std::vector<pid_t> out;
  std::istringstream list(read_file("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children"));
  for (pid_t child; list >> child;) {
    std::string cmd = read_file("/proc/" + std::to_string(child) + "/cmdline");
    for (char& ch : cmd)
      if (ch == '\0') ch = ' ';
    if (cmd.find(word) != std::string::npos) out.push_back(child);
  }
  return out;
}

// Polls `pred` every 10 ms until it holds or `timeout` (scaled: dds_test_util.h) has passed; its
// last value.
template <class Pred> bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + tdaher::dds::test::scaled(timeout);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

}  // namespace tdaher::nodes::test
