#include "tdaher/console/progress_line.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tdaher::console {
namespace {

int terminal_width() {
  winsize w{};
  if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 20) return w.ws_col;
  return 100;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<long long>(std::llround(s));
  char buf[32];
  if (t < 60) {
    std::snprintf(buf, sizeof buf, "%llds", t);
  } else if (t < 3600) {
    std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t % 3600) / 60);
  }
  return buf;
}

std::string format_progress(const Progress& p, int width) {
  const std::string head = p.label + "  " + p.unit + " " + std::to_string(p.done) + "/" + std::to_string(p.total) + " ";
  std::string tail;
  if (p.env_steps_per_s >= 0) tail += "  " + fixed(p.env_steps_per_s, 0) + " env steps/s";
  if (p.updates_per_s >= 0) tail += "  " + fixed(p.updates_per_s, 1) + " updates/s";
  if (p.eta_s >= 0) tail += "  ETA " + format_duration(p.eta_s);
  const int room = width - static_cast<int>(head.size() + tail.size()) - 2;
  std::string line = head;
  if (room >= 5) {
    const int bar = std::min(room, 30);
    const double f =
        p.total > 0 ? std::clamp(static_cast<double>(p.done) / static_cast<double>(p.total), 0.0, 1.0) : 0.0;
    const int filled = static_cast<int>(std::lround(f * bar));
    line.push_back('[');
    line.append(static_cast<std::size_t>(filled), '#');
    line.append(static_cast<std::size_t>(bar - filled), '.');
    line.push_back(']');
  }
  line += tail;
  if (static_cast<int>(line.size()) > width) line.resize(static_cast<std::size_t>(std::max(width, 0)));
  return line;
}

ProgressLine::ProgressLine(bool enabled) : enabled_(enabled) {}
ProgressLine::ProgressLine() : ProgressLine(::isatty(STDOUT_FILENO) == 1) {}
ProgressLine::~ProgressLine() { clear(); }

void ProgressLine::update(const Progress& p) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  // "\x1b[K" erases what a longer earlier line left to the right
  std::printf("\r%s\x1b[K", format_progress(p, terminal_width() - 1).c_str());
  std::fflush(stdout);
  drawn_ = true;
}

void ProgressLine::clear() {
  if (!enabled_ || !drawn_) return;
  std::printf("\r\x1b[K");
  std::fflush(stdout);
  drawn_ = false;
}

}  // namespace tdaher::console
