// Rasterising a log-log plot. Shapes are drawn with coverage from a distance to their edge (a one
// pixel ramp), which anti-aliases lines and markers without supersampling; grid lines and ticks
// are pixel-aligned and crisp. Drawing order: grid, tolerance line, axes, curves and markers (over
// the axes, so that a point on a decade at the edge stays visible), legend, text. The legend goes
// to the corner of the plot area that hides the fewest data.
#include "plot.h"

#include "font.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace app {

namespace {

constexpr int textScale = 2;
constexpr int lineHeight = lineAdvance * textScale; // one line of text, with its gap
constexpr int margin = 16;                          // around everything
constexpr int tickLength = 6;
constexpr int minorTickLength = 3;
constexpr int tickGap = 5;         // between a tick and its label
constexpr int legendPadding = 10;  // inside the legend box
constexpr int legendInset = 12;    // between the legend box and the axes
constexpr int legendSample = 32;   // length of the line sample in a legend entry
constexpr double markerSize = 4.5; // pixels, about the marker's radius
constexpr double curveWidth = 2.0; // pixels

constexpr PlotColour white = {255, 255, 255};
constexpr PlotColour ink = {25, 25, 25};
constexpr PlotColour axisInk = {40, 40, 40};
constexpr PlotColour captionInk = {80, 80, 80};
constexpr PlotColour majorGrid = {218, 218, 218};
constexpr PlotColour minorGrid = {238, 238, 238};
constexpr PlotColour legendBorder = {175, 175, 175};
constexpr PlotColour toleranceInk = {0, 0, 0};

// Eight colours that stay apart on white: the familiar tab10 order, with its grey swapped for cyan
// so that no curve looks like the black tolerance line.
constexpr std::array<PlotColour, 8> palette = {{{31, 119, 180},
                                                {255, 127, 14},
                                                {44, 160, 44},
                                                {214, 39, 40},
                                                {148, 103, 189},
                                                {140, 86, 75},
                                                {227, 119, 194},
                                                {23, 190, 207}}};

enum class Marker { Circle, Square, Triangle, Diamond };

Marker seriesMarker(size_t index) {
  return Marker((index + index / palette.size()) % 4);
}

bool onScale(double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && x > 0.0 && y > 0.0;
}
bool hasTolerance(double tolerance) {
  return tolerance > 0.0 && std::isfinite(tolerance);
}

// ---- pixels -----------------------------------------------------------------------------------

void blendPixel(vk::Rgba8Image& image, int x, int y, PlotColour colour, double coverage) {
  if (x < 0 || y < 0 || x >= int(image.width) || y >= int(image.height) || coverage <= 0.0) return;
  double alpha = std::min(coverage, 1.0);
  uint8_t* texel = &image.texels[(size_t(y) * image.width + size_t(x)) * 4];
  const uint8_t source[3] = {colour.r, colour.g, colour.b};
  for (int channel = 0; channel < 3; ++channel)
    texel[channel] = uint8_t(std::lround(texel[channel] * (1.0 - alpha) + source[channel] * alpha));
  texel[3] = 255;
}

void fillBox(vk::Rgba8Image& image, PixelBox box, PlotColour colour) {
  for (int y = box.top; y < box.bottom; ++y)
    for (int x = box.left; x < box.right; ++x)
      blendPixel(image, x, y, colour, 1.0);
}

void strokeBox(vk::Rgba8Image& image, PixelBox box, PlotColour colour) {
  fillBox(image, {box.left, box.top, box.right, box.top + 1}, colour);
  fillBox(image, {box.left, box.bottom - 1, box.right, box.bottom}, colour);
  fillBox(image, {box.left, box.top, box.left + 1, box.bottom}, colour);
  fillBox(image, {box.right - 1, box.top, box.right, box.bottom}, colour);
}

// A segment `width` pixels wide with round ends, anti-aliased over one pixel.
void drawSegment(vk::Rgba8Image& image, ScreenPoint a, ScreenPoint b, double width, PlotColour colour) {
  double reach = width / 2.0 + 1.0;
  int left = int(std::floor(std::min(a.x, b.x) - reach)), right = int(std::ceil(std::max(a.x, b.x) + reach));
  int top = int(std::floor(std::min(a.y, b.y) - reach)), bottom = int(std::ceil(std::max(a.y, b.y) + reach));
  double dx = b.x - a.x, dy = b.y - a.y, lengthSquared = dx * dx + dy * dy;
  for (int y = top; y <= bottom; ++y) {
    for (int x = left; x <= right; ++x) {
      double px = x + 0.5 - a.x, py = y + 0.5 - a.y;
      double t = lengthSquared > 0.0 ? std::clamp((px * dx + py * dy) / lengthSquared, 0.0, 1.0) : 0.0;
      double distance = std::hypot(px - t * dx, py - t * dy);
      blendPixel(image, x, y, colour, width / 2.0 + 0.5 - distance);
    }
  }
}

// Signed distance (pixels, negative inside) from an offset to the edge of a marker of `size`.
double markerDistance(Marker marker, double dx, double dy, double size) {
  switch (marker) {
  case Marker::Circle: return std::hypot(dx, dy) - size;
  case Marker::Square: return std::max(std::abs(dx), std::abs(dy)) - size * 0.85;
  case Marker::Diamond: return (std::abs(dx) + std::abs(dy) - size * 1.35) / std::sqrt(2.0);
  case Marker::Triangle: {
    // Pointing up; the edge normals in screen space (y down), inradius half the circumradius.
    double circumradius = size * 1.45;
    double edge = std::max({dy, -0.866 * dx - 0.5 * dy, 0.866 * dx - 0.5 * dy});
    return edge - circumradius / 2.0;
  }
  }
  return 0.0;
}

// A filled marker with a thin white halo, so that crossing curves do not merge into it.
void drawMarker(vk::Rgba8Image& image, ScreenPoint centre, Marker marker, PlotColour colour) {
  int reach = int(std::ceil(markerSize * 1.5 + 3.0));
  int cx = int(std::floor(centre.x)), cy = int(std::floor(centre.y));
  for (int y = cy - reach; y <= cy + reach; ++y) {
    for (int x = cx - reach; x <= cx + reach; ++x) {
      double distance = markerDistance(marker, x + 0.5 - centre.x, y + 0.5 - centre.y, markerSize);
      blendPixel(image, x, y, white, 0.5 - (distance - 1.5));
      blendPixel(image, x, y, colour, 0.5 - distance);
    }
  }
}

// ---- text -------------------------------------------------------------------------------------

// One line of text with its top-left corner at (x, y).
void drawText(vk::Rgba8Image& image, int x, int y, const std::string& text, PlotColour colour) {
  for (size_t i = 0; i < text.size(); ++i)
    for (int row = 0; row < glyphHeight; ++row)
      for (int column = 0; column < glyphWidth; ++column)
        if (glyphPixel(text[i], column, row)) {
          int left = x + (int(i) * glyphAdvance + column) * textScale, top = y + row * textScale;
          fillBox(image, {left, top, left + textScale, top + textScale}, colour);
        }
}

// Text turned a quarter turn anticlockwise (read bottom to top); (x, y) is the top-left corner of
// the turned box, which is textHeight wide and textWidth high.
void drawTextUpward(vk::Rgba8Image& image, int x, int y, const std::string& text, PlotColour colour) {
  int length = textWidth(text, 1);
  for (size_t i = 0; i < text.size(); ++i)
    for (int row = 0; row < glyphHeight; ++row)
      for (int column = 0; column < glyphWidth; ++column)
        if (glyphPixel(text[i], column, row)) {
          int along = int(i) * glyphAdvance + column;
          int left = x + row * textScale, top = y + (length - 1 - along) * textScale;
          fillBox(image, {left, top, left + textScale, top + textScale}, colour);
        }
}

void drawTextCentred(vk::Rgba8Image& image, int centreX, int y, const std::string& text, PlotColour colour) {
  drawText(image, centreX - textWidth(text, textScale) / 2, y, text, colour);
}

std::string decadeLabel(int exponent) {
  return "1e" + std::to_string(exponent);
}

// ---- layout -----------------------------------------------------------------------------------

struct Decades {
  int min = 0, max = 1;
};

// Whole powers of ten around [low, high], at least one decade; [1, 10] when there is no data.
Decades decadesAround(double low, double high) {
  if (!(low <= high)) return {};
  Decades decades;
  decades.min = int(std::floor(std::log10(low) + 1e-9));
  decades.max = int(std::ceil(std::log10(high) - 1e-9));
  if (decades.max <= decades.min) decades.max = decades.min + 1;
  return decades;
}

struct DataBounds {
  double xLow = std::numeric_limits<double>::infinity(), xHigh = -xLow, yLow = xLow, yHigh = -xLow;
};

DataBounds dataBounds(const LogLogPlot& plot) {
  DataBounds bounds;
  for (const PlotSeries& series : plot.series) {
    for (size_t i = 0; i < std::min(series.x.size(), series.y.size()); ++i) {
      if (!onScale(series.x[i], series.y[i])) continue;
      bounds.xLow = std::min(bounds.xLow, series.x[i]), bounds.xHigh = std::max(bounds.xHigh, series.x[i]);
      bounds.yLow = std::min(bounds.yLow, series.y[i]), bounds.yHigh = std::max(bounds.yHigh, series.y[i]);
    }
  }
  if (hasTolerance(plot.tolerance)) {
    bounds.yLow = std::min(bounds.yLow, plot.tolerance);
    bounds.yHigh = std::max(bounds.yHigh, plot.tolerance);
  }
  return bounds;
}

// Label every `step`-th decade, the smallest step at which `count` labels of `extent` pixels (and
// a gap) fit in `available` pixels.
int labelStep(Decades decades, int extent, int available) {
  int count = decades.max - decades.min;
  int step = 1;
  while (step < count && (count / step + 1) * (extent + 3 * margin / 2) > available)
    ++step;
  return step;
}

double decadeColumn(const PlotLayout& layout, double log10x) {
  double u = (log10x - layout.xDecadeMin) / double(layout.xDecadeMax - layout.xDecadeMin);
  return layout.area.left + 0.5 + u * (layout.area.right - layout.area.left - 1);
}

double decadeRow(const PlotLayout& layout, double log10y) {
  double v = (log10y - layout.yDecadeMin) / double(layout.yDecadeMax - layout.yDecadeMin);
  return layout.area.bottom - 0.5 - v * (layout.area.bottom - layout.area.top - 1);
}

} // namespace

PlotLayout layoutLogLogPlot(const LogLogPlot& plot) {
  PlotLayout layout;
  DataBounds bounds = dataBounds(plot);
  Decades x = decadesAround(bounds.xLow, bounds.xHigh), y = decadesAround(bounds.yLow, bounds.yHigh);
  layout.xDecadeMin = x.min, layout.xDecadeMax = x.max, layout.yDecadeMin = y.min, layout.yDecadeMax = y.max;
  int yLabelWidth = 0, xLabelWidth = 0;
  for (int e = y.min; e <= y.max; ++e)
    yLabelWidth = std::max(yLabelWidth, textWidth(decadeLabel(e), textScale));
  for (int e = x.min; e <= x.max; ++e)
    xLabelWidth = std::max(xLabelWidth, textWidth(decadeLabel(e), textScale));
  int textRow = textHeight(textScale);
  PixelBox& area = layout.area;
  area.left = margin + (plot.yLabel.empty() ? 0 : textRow + margin) + yLabelWidth + tickGap + tickLength;
  area.top = plot.title.empty() ? margin + textRow / 2 : margin + textRow + margin + textRow / 2;
  area.right = int(plot.width) - std::max(margin + textRow / 2, xLabelWidth / 2 + margin / 2);
  int captionBlock = plot.caption.empty() ? 0 : int(plot.caption.size()) * lineHeight + margin / 2;
  area.bottom = int(plot.height) - margin - captionBlock - (plot.xLabel.empty() ? 0 : lineHeight + margin / 2) -
                (tickLength + tickGap + textRow + margin / 2);
  area.right = std::max(area.right, area.left + 2), area.bottom = std::max(area.bottom, area.top + 2);
  if (!plot.title.empty()) {
    int width = textWidth(plot.title, textScale);
    int left = std::max(0, (area.left + area.right) / 2 - width / 2);
    layout.titleBox = {left, margin, left + width, margin + textRow};
  }
  layout.xLabelStep = labelStep(x, xLabelWidth, area.right - area.left);
  layout.yLabelStep = labelStep(y, textRow, area.bottom - area.top);
  return layout;
}

ScreenPoint toScreen(const PlotLayout& layout, double x, double y) {
  return {decadeColumn(layout, std::log10(x)), decadeRow(layout, std::log10(y))};
}

PlotColour seriesColour(size_t index) {
  return palette[index % palette.size()];
}

namespace {

// ---- plot parts -------------------------------------------------------------------------------

bool labelled(int exponent, int step) {
  return ((exponent % step) + step) % step == 0;
}

// Grid lines and ticks at every decade, and at 2..9 times each decade where there is room.
void drawGridAndTicks(vk::Rgba8Image& image, const PlotLayout& layout, bool ticksOnly) {
  const PixelBox& area = layout.area;
  double xDecadePixels = (area.right - area.left) / double(layout.xDecadeMax - layout.xDecadeMin);
  double yDecadePixels = (area.bottom - area.top) / double(layout.yDecadeMax - layout.yDecadeMin);
  for (int e = layout.xDecadeMin; e <= layout.xDecadeMax; ++e) {
    for (int m = 1; m <= 9 && e + (m > 1) <= layout.xDecadeMax; ++m) {
      if (m > 1 && xDecadePixels < 40.0) break;
      int column = int(std::floor(decadeColumn(layout, e + std::log10(double(m)))));
      int tick = m == 1 ? tickLength : minorTickLength;
      if (ticksOnly)
        fillBox(image, {column, area.bottom, column + 1, area.bottom + tick}, axisInk);
      else
        fillBox(image, {column, area.top, column + 1, area.bottom}, m == 1 ? majorGrid : minorGrid);
    }
  }
  for (int e = layout.yDecadeMin; e <= layout.yDecadeMax; ++e) {
    for (int m = 1; m <= 9 && e + (m > 1) <= layout.yDecadeMax; ++m) {
      if (m > 1 && yDecadePixels < 40.0) break;
      int row = int(std::floor(decadeRow(layout, e + std::log10(double(m)))));
      int tick = m == 1 ? tickLength : minorTickLength;
      if (ticksOnly)
        fillBox(image, {area.left - tick, row, area.left, row + 1}, axisInk);
      else
        fillBox(image, {area.left, row, area.right, row + 1}, m == 1 ? majorGrid : minorGrid);
    }
  }
}

void drawAxes(vk::Rgba8Image& image, const PlotLayout& layout) {
  const PixelBox& area = layout.area;
  strokeBox(image, area, axisInk);
  drawGridAndTicks(image, layout, true);
  int textRow = textHeight(textScale);
  for (int e = layout.xDecadeMin; e <= layout.xDecadeMax; ++e) {
    if (!labelled(e, layout.xLabelStep)) continue;
    int column = int(std::floor(decadeColumn(layout, e)));
    drawTextCentred(image, column, area.bottom + tickLength + tickGap, decadeLabel(e), ink);
  }
  for (int e = layout.yDecadeMin; e <= layout.yDecadeMax; ++e) {
    if (!labelled(e, layout.yLabelStep)) continue;
    int row = int(std::floor(decadeRow(layout, e)));
    std::string label = decadeLabel(e);
    drawText(image, area.left - tickLength - tickGap - textWidth(label, textScale), row - textRow / 2, label, ink);
  }
}

void drawToleranceLine(vk::Rgba8Image& image, const PlotLayout& layout, double tolerance) {
  if (!hasTolerance(tolerance)) return;
  const PixelBox& area = layout.area;
  double y = decadeRow(layout, std::log10(tolerance));
  for (int x = area.left; x < area.right; x += 16) {
    double end = std::min(x + 10.0, double(area.right));
    drawSegment(image, {x + 0.5, y}, {end - 0.5, y}, 2.0, toleranceInk);
  }
}

// Where the "tolerance" label goes: at the right end of the line, above it where there is room.
// Its box includes a white margin; empty without a tolerance.
PixelBox toleranceLabelBox(const PlotLayout& layout, double tolerance) {
  if (!hasTolerance(tolerance)) return {};
  const PixelBox& area = layout.area;
  double y = decadeRow(layout, std::log10(tolerance));
  int width = textWidth("tolerance", textScale), height = textHeight(textScale);
  int left = area.right - margin / 2 - width;
  int top = y - area.top > height + 8 ? int(y) - 6 - height : int(y) + 7;
  return {left - 3, top - 3, left + width + 3, top + height + 3};
}

void drawToleranceLabel(vk::Rgba8Image& image, PixelBox box) {
  if (box.right <= box.left) return;
  fillBox(image, box, white);
  drawText(image, box.left + 3, box.top + 3, "tolerance", toleranceInk);
}

struct Curve {
  std::vector<ScreenPoint> points; // in x order
  size_t offScale = 0;
};

std::vector<Curve> screenCurves(const LogLogPlot& plot, const PlotLayout& layout) {
  std::vector<Curve> curves;
  for (const PlotSeries& series : plot.series) {
    Curve curve;
    std::vector<std::pair<double, double>> points;
    for (size_t i = 0; i < std::min(series.x.size(), series.y.size()); ++i)
      if (onScale(series.x[i], series.y[i])) points.push_back({series.x[i], series.y[i]});
    std::stable_sort(points.begin(), points.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (auto [x, y] : points)
      curve.points.push_back(toScreen(layout, x, y));
    curve.offScale = std::max(series.x.size(), series.y.size()) - points.size();
    curves.push_back(curve);
  }
  return curves;
}

void drawCurves(vk::Rgba8Image& image, const std::vector<Curve>& curves) {
  for (size_t i = 0; i < curves.size(); ++i)
    for (size_t j = 1; j < curves[i].points.size(); ++j)
      drawSegment(image, curves[i].points[j - 1], curves[i].points[j], curveWidth, seriesColour(i));
  for (size_t i = 0; i < curves.size(); ++i)
    for (ScreenPoint point : curves[i].points)
      drawMarker(image, point, seriesMarker(i), seriesColour(i));
}

// ---- legend -----------------------------------------------------------------------------------

std::vector<std::string> legendTexts(const LogLogPlot& plot, const std::vector<Curve>& curves) {
  std::vector<std::string> texts;
  for (size_t i = 0; i < plot.series.size(); ++i) {
    std::string text = plot.series[i].name;
    if (curves[i].offScale > 0) text += " (" + std::to_string(curves[i].offScale) + " off-scale)";
    texts.push_back(text);
  }
  return texts;
}

bool inside(PixelBox box, double x, double y) {
  return x >= box.left && x < box.right && y >= box.top && y < box.bottom;
}

bool overlaps(PixelBox a, PixelBox b) {
  return a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
}

// How much of the plot a legend at `box` would hide: data points and samples along the curves and
// the tolerance line, and a large penalty for covering the tolerance label.
double hiddenData(PixelBox box, const std::vector<Curve>& curves, PixelBox toleranceLabel, double toleranceRow) {
  PixelBox grown = {box.left - 4, box.top - 4, box.right + 4, box.bottom + 4};
  double hidden = overlaps(grown, toleranceLabel) ? 1e6 : 0.0;
  for (const Curve& curve : curves) {
    for (size_t j = 0; j < curve.points.size(); ++j) {
      hidden += inside(grown, curve.points[j].x, curve.points[j].y) ? 10.0 : 0.0;
      if (j == 0) continue;
      ScreenPoint a = curve.points[j - 1], b = curve.points[j];
      int samples = int(std::hypot(b.x - a.x, b.y - a.y) / 4.0) + 1;
      for (int s = 1; s < samples; ++s) {
        double t = double(s) / samples;
        hidden += inside(grown, a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)) ? 1.0 : 0.0;
      }
    }
  }
  if (toleranceLabel.right > toleranceLabel.left)
    for (int x = box.left; x < box.right; x += 4)
      hidden += inside(grown, x, toleranceRow) ? 1.0 : 0.0;
  return hidden;
}

PixelBox placeLegend(const PlotLayout& layout, int width, int height, const std::vector<Curve>& curves,
                     PixelBox toleranceLabel, double toleranceRow) {
  const PixelBox& area = layout.area;
  int left = area.left + legendInset, right = area.right - legendInset - width;
  int top = area.top + legendInset, bottom = area.bottom - legendInset - height;
  // Preference order for ties: top right, top left, bottom right, bottom left.
  const std::array<std::pair<int, int>, 4> corners = {{{right, top}, {left, top}, {right, bottom}, {left, bottom}}};
  PixelBox best;
  double bestHidden = std::numeric_limits<double>::infinity();
  for (auto [x, y] : corners) {
    PixelBox box = {x, y, x + width, y + height};
    double hidden = hiddenData(box, curves, toleranceLabel, toleranceRow);
    if (hidden < bestHidden) best = box, bestHidden = hidden;
  }
  return best;
}

void drawLegend(vk::Rgba8Image& image, const PlotLayout& layout, const LogLogPlot& plot,
                const std::vector<Curve>& curves, PixelBox toleranceLabel) {
  if (plot.series.empty()) return;
  std::vector<std::string> texts = legendTexts(plot, curves);
  int textColumns = 0;
  for (const std::string& text : texts)
    textColumns = std::max(textColumns, textWidth(text, textScale));
  int width = 2 * legendPadding + legendSample + legendPadding + textColumns;
  int height = 2 * legendPadding + int(texts.size()) * lineHeight - (lineHeight - textHeight(textScale));
  double toleranceRow = hasTolerance(plot.tolerance) ? decadeRow(layout, std::log10(plot.tolerance)) : 0.0;
  PixelBox box = placeLegend(layout, width, height, curves, toleranceLabel, toleranceRow);
  fillBox(image, box, white);
  strokeBox(image, box, legendBorder);
  for (size_t i = 0; i < texts.size(); ++i) {
    int top = box.top + legendPadding + int(i) * lineHeight;
    double row = top + textHeight(textScale) / 2.0 - 1.0;
    double left = box.left + legendPadding;
    drawSegment(image, {left, row}, {left + legendSample, row}, curveWidth, seriesColour(i));
    drawMarker(image, {left + legendSample / 2.0, row}, seriesMarker(i), seriesColour(i));
    drawText(image, box.left + 2 * legendPadding + legendSample, top, texts[i], ink);
  }
}

// Title, axis labels and caption lines.
void drawLabels(vk::Rgba8Image& image, const PlotLayout& layout, const LogLogPlot& plot) {
  const PixelBox& area = layout.area;
  int textRow = textHeight(textScale);
  drawText(image, layout.titleBox.left, layout.titleBox.top, plot.title, ink);
  int xLabelTop = area.bottom + tickLength + tickGap + textRow + margin / 2 + (lineHeight - textRow);
  drawTextCentred(image, (area.left + area.right) / 2, xLabelTop, plot.xLabel, ink);
  int yLabelTop = (area.top + area.bottom) / 2 - textWidth(plot.yLabel, textScale) / 2;
  drawTextUpward(image, margin, std::max(0, yLabelTop), plot.yLabel, ink);
  int captionTop = int(plot.height) - margin - int(plot.caption.size()) * lineHeight + (lineHeight - textRow);
  for (size_t i = 0; i < plot.caption.size(); ++i)
    drawText(image, margin, captionTop + int(i) * lineHeight, plot.caption[i], captionInk);
}

} // namespace

vk::Rgba8Image renderLogLogPlot(const LogLogPlot& plot) {
  vk::Rgba8Image image;
  image.width = plot.width;
  image.height = plot.height;
  image.texels.assign(size_t(plot.width) * plot.height * 4, 255);
  if (plot.width == 0 || plot.height == 0) return image;
  PlotLayout layout = layoutLogLogPlot(plot);
  drawGridAndTicks(image, layout, false);
  drawToleranceLine(image, layout, plot.tolerance);
  drawAxes(image, layout);
  std::vector<Curve> curves = screenCurves(plot, layout);
  drawCurves(image, curves);
  PixelBox toleranceLabel = toleranceLabelBox(layout, plot.tolerance);
  drawToleranceLabel(image, toleranceLabel);
  drawLegend(image, layout, plot, curves, toleranceLabel);
  drawLabels(image, layout, plot);
  return image;
}

bool writeLogLogPlot(const std::string& path, const LogLogPlot& plot, std::string& error) {
  return vk::writePng(path, renderLogLogPlot(plot), error);
}

} // namespace app
