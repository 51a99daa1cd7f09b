// Drawing learning curves to a PNG with PLplot's pngcairo driver: one colour per curve, its mean
// as a line over a semi-transparent mean ± std band, a legend, labelled axes and a title.
#pragma once

#include <string>
#include <vector>

#include "tdaher/plot/curves.h"

namespace tdaher::plot {

struct Curve {
  std::string legend;  // e.g. "TDAHER (3 seeds)"
  Band band;
};

struct FigureOptions {
  std::string out;  // the PNG to write
  std::string title, x_label, y_label;
  int width = 900, height = 560;  // pixels
  // y from 0 to 1 (a bit above, so a curve at 1 stays visible) rather than fitted to the data.
  bool unit_y = false;
};

// Writes the figure. PlotError, naming the file, when `out` cannot be written (checked before
// PLplot opens it: PLplot itself would exit the process) or when there is nothing to draw.
void draw_png(const std::vector<Curve>& curves, const FigureOptions& options);

}  // namespace tdaher::plot
