// Runs the real `tdaher` binary (the TDAHER_BINARY define) and collects what it prints.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace tdaher_test {

struct Result {
  int exit_code;
  std::string output;  // stdout and stderr together
};

// `TDAHER_BINARY args 2>&1` through the shell; exit_code -1 when it did not exit normally.
inline Result run_tdaher(const std::string& args) {
  const std::string cmd = std::string(TDAHER_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof(buf), pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace tdaher_test
