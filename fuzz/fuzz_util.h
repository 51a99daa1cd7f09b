// Shared by the harnesses: a finding is reported as an abort with a message, so that libFuzzer
// saves the input that caused it.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#define FUZZ_CHECK(cond)                                                                  \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)

// What x.save() writes (a Ddpg or an EpisodeStore): the bytes a loaded state must reproduce.
template <class T> std::string saved(const T& x) {
  std::ostringstream out;
  x.save(out);
  return out.str();
}
