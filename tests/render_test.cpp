// The default scene rendered offscreen against tests/reference/default.png.
//
// Refresh the reference (after an intended visual change; look at it first):
//   make reference
// which runs: strands render --width 480 --height 270 --frames 90 --out tests/reference/default.png
#include "support.h"

#include "app.h"

#include <algorithm>

namespace {

struct ImageDifference {
  double meanLevels = 0.0;        // mean over pixels of the largest channel difference (0..255)
  double fractionAbove32 = 0.0;   // share of pixels whose largest channel difference exceeds 32
  int maxLevels = 0;
};

ImageDifference compare(const vk::Rgba8Image& a, const vk::Rgba8Image& b) {
  ImageDifference difference;
  size_t pixels = size_t(a.width) * a.height, above = 0;
  double sum = 0.0;
  for (size_t i = 0; i < pixels; ++i) {
    int largest = 0;
    for (int c = 0; c < 3; ++c) largest = std::max(largest, std::abs(int(a.texels[i * 4 + c]) - int(b.texels[i * 4 + c])));
    sum += largest;
    above += largest > 32;
    difference.maxLevels = std::max(difference.maxLevels, largest);
  }
  difference.meanLevels = sum / double(pixels);
  difference.fractionAbove32 = double(above) / double(pixels);
  return difference;
}

// Tolerance: the mean difference under 1 level and under 0.5% of pixels off by more than 32 levels.
// The same device and driver reproduce the image exactly; the margin is for other CPUs' rounding
// under lavapipe, which moves a few strand edges.
TEST(Render, DefaultSceneMatchesTheReferenceImage) {
  vk::resetValidationMessageCount();
  app::AppOptions options;
  options.context.validate = true;
  options.scene = hair::defaultScene();
  options.scene.width = 480;
  options.scene.height = 270;
  app::App app;
  std::string error;
  ASSERT_TRUE(app::createApp(app, options, error)) << error;
  vk::Rgba8Image image = app::renderOffscreen(app, 90);
  app::destroyApp(app);
  EXPECT_EQ(vk::validationMessageCount(), 0u);

  vk::Rgba8Image reference;
  ASSERT_TRUE(vk::readPng(std::string(STRANDS_REFERENCE_DIR) + "/default.png", reference, error)) << error;
  ASSERT_EQ(image.width, reference.width);
  ASSERT_EQ(image.height, reference.height);
  ImageDifference difference = compare(image, reference);
  std::string actual = std::string(STRANDS_TEST_OUTPUT_DIR) + "/default_actual.png";
  vk::writePng(actual, image, error);
  EXPECT_LT(difference.meanLevels, 1.0) << "see " << actual;
  EXPECT_LT(difference.fractionAbove32, 0.005) << "see " << actual;

  // The image is not blank: hair covers a good part of it and differs from the background.
  size_t lit = 0;
  for (size_t i = 0; i < image.texels.size(); i += 4) lit += std::abs(int(image.texels[i]) - 41) > 20;
  EXPECT_GT(double(lit) / (image.width * image.height), 0.1);
}

} // namespace
