// Log-log plots for work-precision diagrams, rasterised on the CPU into an RGBA8 image and written
// as PNG, with no plotting library: decade axes padded from the data, grid, one colour and marker
// shape per series, a legend, an optional dashed tolerance line and caption lines for the
// provenance (device, driver, counts). Text uses the bitmap font in font.h at 2x scale.
#pragma once
#include "vk/image_file.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace app {

// One curve: points (x[i], y[i]) joined in x order, with a marker at each. Points with x <= 0,
// y <= 0, a non-finite coordinate, or no partner (x and y of different lengths) are skipped and
// counted in the legend as "(n off-scale)".
struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
};

struct LogLogPlot {
  std::string title, xLabel, yLabel;
  std::vector<std::string> caption; // lines under the plot (device, driver, counts)
  std::vector<PlotSeries> series;
  double tolerance = 0.0; // > 0: a horizontal dashed line at y = tolerance, labelled "tolerance"
  uint32_t width = 960, height = 640;
};

struct PixelBox {
  int left = 0, top = 0, right = 0, bottom = 0; // columns [left, right), rows [top, bottom)
};

// Where things go: the plot area (its outermost pixels are the axes frame), the title, and the
// axis ranges as powers of ten, padded from the data (and the tolerance) to whole decades.
struct PlotLayout {
  PixelBox area;
  PixelBox titleBox; // empty without a title
  int xDecadeMin = 0, xDecadeMax = 1, yDecadeMin = 0, yDecadeMax = 1;
  int xLabelStep = 1, yLabelStep = 1; // label every n-th decade so that labels do not collide
};

struct ScreenPoint {
  double x = 0.0, y = 0.0; // pixels; pixel (i, j) spans [i, i + 1) x [j, j + 1)
};

struct PlotColour {
  uint8_t r = 0, g = 0, b = 0;
};

PlotLayout layoutLogLogPlot(const LogLogPlot& plot);
// Where the data point (x, y), both > 0, lands in the image.
ScreenPoint toScreen(const PlotLayout& layout, double x, double y);
// The colour of series `index` (a fixed palette of 8, then repeating with another marker shape).
PlotColour seriesColour(size_t index);

vk::Rgba8Image renderLogLogPlot(const LogLogPlot& plot);
// Renders and writes a PNG atomically; on failure `error` names the path and the reason.
bool writeLogLogPlot(const std::string& path, const LogLogPlot& plot, std::string& error);

} // namespace app
