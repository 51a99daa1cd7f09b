#include "tdaher/plot/figure.h"

#include <plplot.h>

#include <algorithm>
#include <array>
#include <cerrno>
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
// cmap0 indices: 0 the background, 1 text and axes, 2 the grid, kFirstCurve + i curve i.
constexpr PLINT kText = 1, kGrid = 2, kFirstCurve = 3;
constexpr PLFLT kBandAlpha = 0.22;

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
  plvpor(0.09, 0.97, 0.11, 0.91);
  plwind(x.lo, x.hi, y.lo, y.hi);
  plcol0(kGrid);
  plwidth(0.5);
  pllsty(3);
  plbox("g", 0, 0, "g", 0, 0);
  pllsty(1);
}

void draw_axes(const FigureOptions& o) {
  plcol0(kText);
  plwidth(1.0);
  plbox("bcnst", 0, 0, "bcnstv", 0, 0);
  pllab(escaped(o.x_label).c_str(), escaped(o.y_label).c_str(), escaped(o.title).c_str());
}

void draw_legend(const std::vector<Curve>& curves) {
  const auto n = static_cast<PLINT>(curves.size());
  std::vector<std::string> texts;
  for (const Curve& c : curves) texts.push_back(escaped(c.legend));
  std::vector<const char*> text_ptrs;
  for (const std::string& t : texts) text_ptrs.push_back(t.c_str());
  std::vector<PLINT> opts(curves.size(), PL_LEGEND_LINE), text_colours(curves.size(), kText), colours, styles(curves.size(), 1);
  std::vector<PLFLT> widths(curves.size(), 2.5);
  for (PLINT i = 0; i < n; ++i) colours.push_back(kFirstCurve + i % static_cast<PLINT>(kCurveColours.size()));
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           PL_POSITION_BOTTOM | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.02, 0.03, 0.08, 0, kText, 1, 0, 0, n,
           opts.data(), 1.0, 0.9, 2.0, 1.0, text_colours.data(), text_ptrs.data(), nullptr, nullptr, nullptr,
           nullptr, colours.data(), styles.data(), widths.data(), nullptr, nullptr, nullptr, nullptr);
}

}  // namespace

void draw_png(const std::vector<Curve>& curves, const FigureOptions& o) {
  if (curves.empty()) throw PlotError(o.out + ": nothing to draw (no curves)");
  check_writable(o.out);
  const auto [x, y] = axis_ranges(curves, o.unit_y);

  plsdev("pngcairo");
  plsfnam(o.out.c_str());
  plspage(0, 0, o.width, o.height, 0, 0);
  plscmap0n(kFirstCurve + static_cast<PLINT>(std::min(curves.size(), kCurveColours.size())));
  plscol0(0, 255, 255, 255);
  plscol0(kText, 0, 0, 0);
  plscol0(kGrid, 190, 190, 190);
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
  draw_axes(o);
  draw_legend(curves);
  plend();
}

}  // namespace tdaher::plot
