// A live one-line progress bar for long work (an epoch of training, an evaluation, a render):
// redrawn in place with '\r' when stdout is a terminal, absent otherwise, so logs and pipes get
// only the plain lines they always got.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace tdaher::console {

struct Progress {
  std::string label;  // e.g. "epoch 3" or "eval"
  std::string unit;   // what done/total count: "cycle", "episode", "frame"
  std::int64_t done = 0, total = 0;
  double env_steps_per_s = -1;  // < 0: not shown
  double updates_per_s = -1;    // < 0: not shown
  double eta_s = -1;            // seconds left to the end of the whole job; < 0: unknown
};

// "epoch 3  cycle 17/50 [######........]  1520 env steps/s  60.8 updates/s  ETA 4m12s", at most
// `width` characters (the bar shrinks first, then the text is cut).
std::string format_progress(const Progress& p, int width = 100);
// "45s", "4m12s", "2h05m"; "?" for a negative or non-finite number.
std::string format_duration(double seconds);

class ProgressLine {
 public:
  // enabled: draw at all (default: stdout is a terminal).
  explicit ProgressLine(bool enabled);
  ProgressLine();
  ~ProgressLine();  // clears the line
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // Redraws the line, at most every 100 ms (the last call within that time is dropped).
  void update(const Progress& p);
  // Erases the line, so that the next printed line starts at column 0. Call before printing.
  void clear();
  bool enabled() const { return enabled_; }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace tdaher::console
