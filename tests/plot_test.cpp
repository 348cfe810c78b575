// The log-log plot writer: points land where the layout says with their series' colour, bad
// points are skipped, the tolerance line sits on its row, text stays in its box, and writing
// fails with a message naming the path. Also writes an example work-precision diagram to look at.
#include "font.h"
#include "plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace {

using namespace app;

struct Texel {
  uint8_t r, g, b;
};

Texel texelAt(const vk::Rgba8Image& image, int x, int y) {
  const uint8_t* texel = &image.texels[(size_t(y) * image.width + size_t(x)) * 4];
  return {texel[0], texel[1], texel[2]};
}

Texel texelAt(const vk::Rgba8Image& image, ScreenPoint point) {
  return texelAt(image, int(std::floor(point.x)), int(std::floor(point.y)));
}

bool isColour(Texel texel, PlotColour colour) {
  return texel.r == colour.r && texel.g == colour.g && texel.b == colour.b;
}
bool isWhite(Texel texel) {
  return texel.r == 255 && texel.g == 255 && texel.b == 255;
}
bool isDark(Texel texel) {
  return texel.r < 60 && texel.g < 60 && texel.b < 60;
}

LogLogPlot twoSeriesPlot() {
  LogLogPlot plot;
  plot.title = "Work-precision";
  plot.xLabel = "GPU time per frame (ms)";
  plot.yLabel = "max error";
  plot.series.push_back({"first", {0.01, 0.1, 1.0}, {1e-1, 1e-3, 1e-5}});
  plot.series.push_back({"second", {0.02, 0.3, 3.0}, {3e-2, 3e-4, 3e-6}});
  return plot;
}

TEST(Plot, ImageHasTheRequestedSize) {
  LogLogPlot plot = twoSeriesPlot();
  plot.width = 517;
  plot.height = 333;
  vk::Rgba8Image image = renderLogLogPlot(plot);
  EXPECT_EQ(image.width, 517u);
  EXPECT_EQ(image.height, 333u);
  ASSERT_EQ(image.texels.size(), size_t(517) * 333 * 4);
  for (size_t i = 3; i < image.texels.size(); i += 4)
    ASSERT_EQ(image.texels[i], 255) << "opaque everywhere";
}

TEST(Plot, MarkerAtADataPointHasTheSeriesColour) {
  LogLogPlot plot = twoSeriesPlot();
  vk::Rgba8Image image = renderLogLogPlot(plot);
  PlotLayout layout = layoutLogLogPlot(plot);
  EXPECT_EQ(layout.xDecadeMin, -2);
  EXPECT_EQ(layout.xDecadeMax, 1);
  EXPECT_EQ(layout.yDecadeMin, -6);
  EXPECT_EQ(layout.yDecadeMax, -1);
  ASSERT_FALSE(isColour({seriesColour(0).r, seriesColour(0).g, seriesColour(0).b}, seriesColour(1)));
  for (size_t s = 0; s < plot.series.size(); ++s)
    for (size_t i = 0; i < plot.series[s].x.size(); ++i) {
      ScreenPoint point = toScreen(layout, plot.series[s].x[i], plot.series[s].y[i]);
      EXPECT_TRUE(isColour(texelAt(image, point), seriesColour(s))) << "series " << s << " point " << i;
    }
  // Halfway along the first segment of the first series (in log space) lies on its line.
  ScreenPoint middle = toScreen(layout, std::sqrt(0.01 * 0.1), 1e-2);
  EXPECT_TRUE(isColour(texelAt(image, middle), seriesColour(0)));
  // A point inside the axes, off the curves, the grid and the legend, stays background.
  EXPECT_TRUE(isWhite(texelAt(image, toScreen(layout, 0.015, 4.5e-6))));
}

TEST(Plot, NonPositiveAndNonFinitePointsAreSkipped) {
  LogLogPlot plot;
  plot.series.push_back({"mixed", {1e-3, 1e6, 1e-2, 1e9, -1.0, 1e-1}, {1e2, 0.0, 1e1, NAN, 5.0, 1e0}});
  plot.series.push_back({"nothing on scale", {0.0, INFINITY}, {1.0, 1.0}});
  plot.series.push_back({"empty", {}, {}});
  PlotLayout layout = layoutLogLogPlot(plot);
  EXPECT_EQ(layout.xDecadeMin, -3) << "the skipped points do not widen the axes";
  EXPECT_EQ(layout.xDecadeMax, -1);
  EXPECT_EQ(layout.yDecadeMin, 0);
  EXPECT_EQ(layout.yDecadeMax, 2);
  vk::Rgba8Image image = renderLogLogPlot(plot);
  for (double x : {1e-3, 1e-2, 1e-1})
    EXPECT_TRUE(isColour(texelAt(image, toScreen(layout, x, 1e-1 / x)), seriesColour(0))) << x;
}

TEST(Plot, ASinglePointGetsOneDecadePerAxis) {
  LogLogPlot plot;
  plot.series.push_back({"one", {3e-2}, {1e2}});
  PlotLayout layout = layoutLogLogPlot(plot);
  EXPECT_EQ(layout.xDecadeMin, -2);
  EXPECT_EQ(layout.xDecadeMax, -1);
  EXPECT_EQ(layout.yDecadeMin, 2);
  EXPECT_EQ(layout.yDecadeMax, 3);
  vk::Rgba8Image image = renderLogLogPlot(plot);
  EXPECT_TRUE(isColour(texelAt(image, toScreen(layout, 3e-2, 1e2)), seriesColour(0)));
}

int darkPixelsInRow(const vk::Rgba8Image& image, const PixelBox& area, int row) {
  int dark = 0;
  for (int x = area.left + 1; x < area.right - 1; ++x)
    dark += isDark(texelAt(image, x, row));
  return dark;
}

TEST(Plot, ToleranceLineIsDashedAtItsRow) {
  LogLogPlot plot = twoSeriesPlot();
  plot.tolerance = 2e-4;
  PlotLayout layout = layoutLogLogPlot(plot);
  vk::Rgba8Image image = renderLogLogPlot(plot);
  int row = int(std::floor(toScreen(layout, 1.0, plot.tolerance).y));
  int width = layout.area.right - layout.area.left - 2;
  int onLine = darkPixelsInRow(image, layout.area, row);
  EXPECT_GT(onLine, width * 4 / 10) << "dashes cover most of the row";
  EXPECT_LT(onLine, width * 8 / 10) << "with gaps between them";
  EXPECT_LT(darkPixelsInRow(image, layout.area, row + 4), width / 10) << "the line is thin";
  plot.tolerance = 0.0;
  EXPECT_LT(darkPixelsInRow(renderLogLogPlot(plot), layout.area, row), width / 10) << "no line without tolerance";
}

TEST(Plot, TextIsDrawnInsideTheTitleBoxAndNowhereElseAbove) {
  LogLogPlot plot = twoSeriesPlot();
  PlotLayout layout = layoutLogLogPlot(plot);
  vk::Rgba8Image image = renderLogLogPlot(plot);
  const PixelBox& title = layout.titleBox;
  ASSERT_GT(title.right - title.left, textWidth("Work", 2));
  int inTitle = 0, strays = 0;
  // The top y tick label is centred on the top edge of the axes, half a text height above it.
  int aboveTickLabels = layout.area.top - textHeight(2) / 2 - 1;
  for (int y = 0; y < aboveTickLabels; ++y)
    for (int x = 0; x < int(image.width); ++x) {
      bool insideTitle = x >= title.left && x < title.right && y >= title.top && y < title.bottom;
      bool ink = !isWhite(texelAt(image, x, y));
      inTitle += insideTitle && ink;
      strays += !insideTitle && ink;
    }
  EXPECT_GT(inTitle, 100);
  EXPECT_EQ(strays, 0);
}

TEST(Plot, WritingToAnUnwritablePathFailsNamingIt) {
  std::string path = "/nonexistent-directory/plot.png";
  std::string error;
  EXPECT_FALSE(writeLogLogPlot(path, twoSeriesPlot(), error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  EXPECT_EQ(file, nullptr) << "nothing written";
  if (file) std::fclose(file);
}

// Made-up numbers in the shape of a real work-precision diagram; look at the PNG.
LogLogPlot exampleDiagram() {
  LogLogPlot plot;
  plot.title = "Strand stretch vs. GPU time (example data)";
  plot.xLabel = "GPU time per frame (ms)";
  plot.yLabel = "max |length / rest - 1|";
  plot.caption = {"device: Example GPU (driver 1.2.3)", "6000 strands x 16 particles, 120 frames, dt 1/60 s"};
  plot.tolerance = 1e-3;
  plot.series.push_back({"DFTL", {0.21, 0.35, 0.62, 1.1, 2.0}, {4e-7, 3e-7, 2.5e-7, 2.2e-7, 2e-7}});
  plot.series.push_back({"PBD", {0.18, 0.33, 0.6, 1.15, 2.2}, {3e-2, 8e-3, 1.9e-3, 4.5e-4, 1.1e-4}});
  plot.series.push_back({"XPBD", {0.2, 0.37, 0.66, 1.2, 2.3}, {1.2e-2, 2.5e-3, 6e-4, 1.4e-4, 3.1e-5}});
  plot.series.push_back({"Jacobi", {0.15, 0.27, 0.5, 0.95, 1.8}, {0.2, 7e-2, 2.4e-2, 8e-3, 0.0}});
  return plot;
}

TEST(Plot, WritesAnExampleDiagram) {
  std::string path = STRANDS_TEST_OUTPUT_DIR "/plot_example.png";
  std::string error;
  ASSERT_TRUE(writeLogLogPlot(path, exampleDiagram(), error)) << error;
  vk::Rgba8Image image;
  ASSERT_TRUE(vk::readPng(path, image, error)) << error;
  EXPECT_EQ(image.width, 960u);
  EXPECT_EQ(image.height, 640u);
  EXPECT_EQ(image.texels, renderLogLogPlot(exampleDiagram()).texels);
}

} // namespace
