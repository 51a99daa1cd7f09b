// Where a loop's wall time goes: the seconds it spends in each of its named parts, two clock reads
// around each (cheap enough to measure always), and its process's CPU seconds beside them. The
// distributed nodes print it at their end with `train.profile` (docs/results/scaling.md), as the
// in-process trainer prints its LockstepTrainer::PhaseSeconds.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace tdaher::util {

class PhaseClock {
 public:
  using Clock = std::chrono::steady_clock;

  // Runs f(), adds its wall seconds to `part` (a string literal: parts are told apart by their
  // text, and listed in the order they first appear) and returns what f() returns.
  template <class F> decltype(auto) time(const char* part, F&& f) {
    const Adder add{*this, part, Clock::now()};
    return f();
  }
  void add(const char* part, double seconds) {
    for (auto& [name, s] : parts_) {
      if (name == part || std::strcmp(name, part) == 0) {
        s += seconds;
        return;
      }
    }
    parts_.emplace_back(part, seconds);
  }
  // The parts of another clock (another thread's) added to this one's.
  void merge(const PhaseClock& other) {
    for (const auto& [name, s] : other.parts_) add(name, s);
  }

  // "profile: WHO: 12.3 s wall, 10.1 s CPU (this process): part 5.0 s (41%), ..., other 1.2 s (10%)",
  // shares of `wall` (the loop's seconds since it started); "other" is what no part covered.
  std::string summary(const std::string& who, double wall) const {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    std::string out = "profile: " + who + ": " + format("%.1f s wall, %.1f s CPU (this process):", wall, cpu);
    double covered = 0;
    const auto share = [&](const char* name, double s) {
      out += format(" %s %.1f s (%.0f%%)", name, s, wall > 0 ? 100.0 * s / wall : 0.0);
    };
    for (const auto& [name, s] : parts_) {
      share(name, s);
      covered += s;
    }
    share("other", std::max(0.0, wall - covered));
    return out;
  }

 private:
  struct Adder {
    PhaseClock& clock;
    const char* part;
    Clock::time_point start;
    ~Adder() { clock.add(part, std::chrono::duration<double>(Clock::now() - start).count()); }
  };
  template <class... A> static std::string format(const char* f, A... a) {
    char buffer[256];
    std::snprintf(buffer, sizeof buffer, f, a...);
    return buffer;
  }

  std::vector<std::pair<const char*, double>> parts_;
};

}  // namespace tdaher::util
