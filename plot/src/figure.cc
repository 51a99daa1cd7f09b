#include "tdaher/plot/figure.h"

#include <plplot.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>

namespace tdaher::plot {
namespace {

struct Rgb {
  PLINT r, g, b;
};

// Colour-blind-safe (Okabe & Ito), distinct in grey too; curve i takes kCurveColours[i % 8].
constexpr std::array<Rgb, 8> kCurveColours{{{0, 114, 178},
                                            {213, 94, 0},
                                            {0, 158, 115},
                                            {204, 121, 167},
                                            {230, 159, 0},
                                            {86, 180, 233},
                                            {148, 0, 211},
                                            {90, 90, 90}}};
// cmap0 indices: 0 the background, 1 text and axes, 2 the grid, 3 the legend's background,
// kFirstCurve + i curve i.
constexpr PLINT kText = 1, kGrid = 2, kLegendBackground = 3, kFirstCurve = 4;
constexpr PLFLT kBandAlpha = 0.22;
// The plot area in normalised page coordinates.
constexpr PLFLT kLeft = 0.09, kRight = 0.97, kBottom = 0.11, kTop = 0.91;

// PLplot reads '#' as its escape character.
std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '#' ? std::string("##") : std::string(1, c);
  return out;
}

void check_writable(const std::string& path) {
  std::ofstream probe(path, std::ios::binary | std::ios::trunc);
  if (!probe) throw PlotError(path + ": cannot be written (" + std::strerror(errno) + ")");
}

struct Range {
  PLFLT lo = std::numeric_limits<PLFLT>::infinity(), hi = -std::numeric_limits<PLFLT>::infinity();
  void add(PLFLT v) { lo = std::min(lo, v), hi = std::max(hi, v); }
  void widen_if_flat() {
    if (hi <= lo) lo -= 1, hi += 1;
  }
};

// x from 0 when every x is positive (env steps start at the first epoch's count), to the last x;
// y over the bands with 5 % margins, or [0, 1.02] for rates.
std::pair<Range, Range> axis_ranges(const std::vector<Curve>& curves, bool unit_y) {
  Range x, y;
  for (const Curve& c : curves) {
    for (std::size_t i = 0; i < c.band.x.size(); ++i) {
      x.add(c.band.x[i]);
      y.add(c.band.mean[i] - c.band.std[i]);
      y.add(c.band.mean[i] + c.band.std[i]);
    }
  }
  if (x.lo > 0) x.lo = 0;
  x.widen_if_flat();
  if (unit_y) return {x, Range{0, 1.02}};
  y.widen_if_flat();
  const PLFLT margin = 0.05 * (y.hi - y.lo);
  return {x, Range{y.lo - margin, y.hi + margin}};
}

// Tick labels: on an axis reaching 100,000 or more, 40000 -> "40k" and 1500000 -> "1.5M" (env
// steps without PLplot's "(x10^5)"); else as printed by %g. `data` points to the axis' largest |value|.
extern "C" void tick_label(PLINT, PLFLT value, char* label, PLINT length, PLPointer data) {
  const double top = *static_cast<const PLFLT*>(data);
  const auto n = static_cast<std::size_t>(length);
  if (std::fabs(value) < 1e-12 * std::max(1.0, top))
    std::snprintf(label, n, "0");
  else if (top >= 1e7)
    std::snprintf(label, n, "%gM", value / 1e6);
  else if (top >= 1e5)
    std::snprintf(label, n, "%gk", value / 1e3);
  else
    std::snprintf(label, n, "%g", value);
}

// A tick step of 1, 2 or 5 times a power of ten giving about 8 intervals over `span`.
PLFLT tick_step(PLFLT span) {
  const PLFLT raw = span / 8, power = std::pow(10.0, std::floor(std::log10(raw)));
  for (PLFLT m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10 * power;
}

void set_colour(PLINT index, const Rgb& c, PLFLT alpha) {
  plscol0a(index, c.r, c.g, c.b, alpha);
  plcol0(index);
}

// The band as one polygon: the upper edge left to right, the lower edge back.
void draw_band(const Band& b, PLINT colour, const Rgb& rgb) {
  if (b.x.size() < 2) return;
  std::vector<PLFLT> xs(b.x), ys;
  xs.insert(xs.end(), b.x.rbegin(), b.x.rend());
  for (std::size_t i = 0; i < b.x.size(); ++i) ys.push_back(b.mean[i] + b.std[i]);
  for (std::size_t i = b.x.size(); i-- > 0;) ys.push_back(b.mean[i] - b.std[i]);
  set_colour(colour, rgb, kBandAlpha);
  plfill(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
}

void draw_mean(const Band& b, PLINT colour, const Rgb& rgb) {
  set_colour(colour, rgb, 1.0);
  plwidth(2.5);
  plline(static_cast<PLINT>(b.x.size()), b.x.data(), b.mean.data());
  if (b.x.size() == 1) plpoin(1, b.x.data(), b.mean.data(), 17);
}

void draw_frame(const Range& x, const Range& y) {
  plvpor(kLeft, kRight, kBottom, kTop);
  plwind(x.lo, x.hi, y.lo, y.hi);
  plcol0(kGrid);
  plwidth(0.5);
  pllsty(3);
  plbox("g", tick_step(x.hi - x.lo), 0, "g", 0, 0);
  pllsty(1);
}

void draw_axes(const Range& x, const Range& y, const FigureOptions& o) {
  plcol0(kText);
  plwidth(1.0);
  PLFLT x_top = std::max(std::fabs(x.lo), std::fabs(x.hi)), y_top = std::max(std::fabs(y.lo), std::fabs(y.hi));
  plslabelfunc(tick_label, &x_top);
  plbox("bcnsto", tick_step(x.hi - x.lo), 0, "", 0, 0);
  plslabelfunc(tick_label, &y_top);
  plbox("", 0, 0, "bcnstvo", 0, 0);
  plslabelfunc(nullptr, nullptr);
  pllab(escaped(o.x_label).c_str(), escaped(o.y_label).c_str(), escaped(o.title).c_str());
}

// How many of the curves' points (means and band edges, each segment sampled 16 times) fall in the
// box of relative width `w` and height `h` at a corner (right? top?) of the plot area.
int points_in_corner(const std::vector<Curve>& curves, const Range& x, const Range& y, bool right, bool top, PLFLT w,
                     PLFLT h) {
  const auto inside = [&](PLFLT px, PLFLT py) {
    const PLFLT u = (px - x.lo) / (x.hi - x.lo), v = (py - y.lo) / (y.hi - y.lo);
    return (right ? u >= 1 - w : u <= w) && (top ? v >= 1 - h : v <= h);
  };
  int count = 0;
  for (const Curve& c : curves) {
    const Band& b = c.band;
    for (int edge = -1; edge <= 1; ++edge) {
      for (std::size_t i = 0; i < b.x.size(); ++i) {
        const std::size_t j = std::min(i + 1, b.x.size() - 1);
        for (int k = 0; k < 16; ++k) {
          const PLFLT t = k / 16.0;
          const PLFLT px = b.x[i] + t * (b.x[j] - b.x[i]);
          const PLFLT yi = b.mean[i] + edge * b.std[i], yj = b.mean[j] + edge * b.std[j];
          count += inside(px, yi + t * (yj - yi)) ? 1 : 0;
        }
      }
    }
  }
  return count;
}

// The legend's corner: the one of bottom right, top left, top right, bottom left (in that order
// of preference) that the fewest curve points fall in.
PLINT legend_position(const std::vector<Curve>& curves, const Range& x, const Range& y) {
  const PLFLT h = 0.06 + 0.065 * static_cast<PLFLT>(curves.size()), w = 0.5;
  const std::array<std::pair<bool, bool>, 4> corners{{{true, false}, {false, true}, {true, true}, {false, false}}};
  int best = std::numeric_limits<int>::max();
  PLINT position = 0;
  for (const auto& [right, top] : corners) {
    const int n = points_in_corner(curves, x, y, right, top, w, h);
    if (n < best) {
      best = n;
      position = (right ? PL_POSITION_RIGHT : PL_POSITION_LEFT) | (top ? PL_POSITION_TOP : PL_POSITION_BOTTOM);
    }
  }
  return position | PL_POSITION_INSIDE;
}

// Draws the legend with its text at `text_scale`; returns its width as a fraction of the frame's.
PLFLT draw_legend(const std::vector<Curve>& curves, PLINT position, PLFLT text_scale) {
  const auto n = static_cast<PLINT>(curves.size());
  std::vector<std::string> texts;
  for (const Curve& c : curves) texts.push_back(escaped(c.legend));
  std::vector<const char*> text_ptrs;
  for (const std::string& t : texts) text_ptrs.push_back(t.c_str());
  std::vector<PLINT> opts(curves.size(), PL_LEGEND_LINE), text_colours(curves.size(), kText), colours,
      styles(curves.size(), 1);
  std::vector<PLFLT> widths(curves.size(), 2.5);
  for (PLINT i = 0; i < n; ++i) colours.push_back(kFirstCurve + i % static_cast<PLINT>(kCurveColours.size()));
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02, 0.03, 0.08, kLegendBackground, kGrid,
           1, 0, 0, n, opts.data(), 1.0, text_scale, 2.0, 0.0, text_colours.data(), text_ptrs.data(), nullptr, nullptr,
           nullptr, nullptr, colours.data(), styles.data(), widths.data(), nullptr, nullptr, nullptr, nullptr);
  return w;
}

// One rendering of the figure to o.out with the legend's text at `legend_text_scale`; returns the
// legend's width as a fraction of the frame's.
PLFLT render(const std::vector<Curve>& curves, const FigureOptions& o, PLFLT legend_text_scale) {
  const auto [x, y] = axis_ranges(curves, o.unit_y);
  plsdev("pngcairo");
  plsfnam(o.out.c_str());
  plspage(0, 0, o.width, o.height, 0, 0);
  plscmap0n(kFirstCurve + static_cast<PLINT>(std::min(curves.size(), kCurveColours.size())));
  plscol0(0, 255, 255, 255);
  plscol0(kText, 0, 0, 0);
  plscol0(kGrid, 190, 190, 190);
  plscol0a(kLegendBackground, 255, 255, 255, 0.85);
  plinit();
  pladv(0);
  plschr(0, 0.85);
  draw_frame(x, y);
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const auto index = kFirstCurve + static_cast<PLINT>(i % kCurveColours.size());
    draw_band(curves[i].band, index, kCurveColours[i % kCurveColours.size()]);
  }
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const auto index = kFirstCurve + static_cast<PLINT>(i % kCurveColours.size());
    draw_mean(curves[i].band, index, kCurveColours[i % kCurveColours.size()]);
  }
  draw_axes(x, y, o);
  const PLFLT legend_width = draw_legend(curves, legend_position(curves, x, y), legend_text_scale);
  plend();
  return legend_width;
}

}  // namespace

void draw_png(const std::vector<Curve>& curves, const FigureOptions& o) {
  if (curves.empty()) throw PlotError(o.out + ": nothing to draw (no curves)");
  check_writable(o.out);
  // PLplot sizes the legend from its text, and long labels push it past the frame; it only says
  // how wide the legend came out once drawn, so a legend too wide is drawn again, smaller.
  constexpr PLFLT kTextScale = 0.9, kMaxWidth = 0.95;
  const PLFLT width = render(curves, o, kTextScale);
  if (width > kMaxWidth) render(curves, o, kTextScale * kMaxWidth / width * 0.97);
}

}  // namespace tdaher::plot
