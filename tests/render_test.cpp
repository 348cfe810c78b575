// The default scene rendered offscreen against tests/reference/default.png.
//
// Refresh the references (after an intended visual change; look at them first):
//   make reference
// which runs strands render --width 480 --height 270 --frames 90 for the default and Sintel scenes.
#include "support.h"

#include "app.h"

#include "hair/scene_file.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cstring>
#include <fstream>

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

// Starts `app` on the scene with validation on and its message count reset; false, with the
// failure noted, when it does not start.
bool startValidated(app::App& app, const hair::Scene& scene) {
  vk::resetValidationMessageCount();
  app::AppOptions options;
  options.context.validate = true;
  options.scene = scene;
  std::string error;
  app::Created created = app::createApp(app, options, error);
  EXPECT_EQ(created, app::Created::Ok) << error;
  return created == app::Created::Ok;
}

vk::Rgba8Image renderScene(hair::Scene scene) {
  scene.width = 480;
  scene.height = 270;
  app::App app;
  if (!startValidated(app, scene)) {
    app::destroyApp(app);
    return {};
  }
  vk::Rgba8Image image = app::renderOffscreen(app, 90);
  EXPECT_EQ(app::loopLimitError(app), ""); // no invocation reached lavapipe's loop limit
  app::destroyApp(app);
  EXPECT_EQ(vk::validationMessageCount(), 0u);
  return image;
}

// Tolerance: the mean difference under 1 level and under 0.5% of pixels off by more than 32 levels.
// The same device and driver reproduce the image exactly; the margin is for other CPUs' rounding
// under lavapipe, which moves a few strand edges.
void expectMatchesReference(const vk::Rgba8Image& image, const std::string& name) {
  vk::Rgba8Image reference;
  std::string error;
  ASSERT_TRUE(vk::readPng(std::string(STRANDS_REFERENCE_DIR) + "/" + name + ".png", reference, error)) << error;
  ASSERT_EQ(image.width, reference.width);
  ASSERT_EQ(image.height, reference.height);
  ImageDifference difference = compare(image, reference);
  std::string actual = std::string(STRANDS_TEST_OUTPUT_DIR) + "/" + name + "_actual.png";
  vk::writePng(actual, image, error);
  EXPECT_LT(difference.meanLevels, 1.0) << "see " << actual;
  EXPECT_LT(difference.fractionAbove32, 0.005) << "see " << actual;
  std::printf("%s: mean difference %.3f levels, %.4f%% of pixels over 32, max %d\n", name.c_str(),
              difference.meanLevels, 100.0 * difference.fractionAbove32, difference.maxLevels);
}

// The share of pixels that differ from the background clear colour (41, 43, 48).
double coverage(const vk::Rgba8Image& image) {
  size_t lit = 0;
  for (size_t i = 0; i < image.texels.size(); i += 4) lit += std::abs(int(image.texels[i]) - 41) > 20;
  return double(lit) / (double(image.width) * image.height);
}

// The references are the fixed-function renderer's (the geometry shader); the compute rasterizer,
// lavapipe's default, is held to them through the tests below.
TEST(Render, DefaultSceneMatchesTheReferenceImage) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Geometry;
  vk::Rgba8Image image = renderScene(scene);
  expectMatchesReference(image, "default");
  EXPECT_GT(coverage(image), 0.1); // not blank: the hair covers a good part of the frame
}

// The vertex-shader expansion draws the same triangles as the geometry shader: the images agree
// (measured on lavapipe: mean 0.0023 levels, max 18 on a few edge pixels).
TEST(Render, VertexExpansionMatchesTheGeometryShader) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Geometry;
  vk::Rgba8Image geometry = renderScene(scene);
  scene.expansion = hair::Expansion::Vertex;
  vk::Rgba8Image vertex = renderScene(scene);
  ImageDifference difference = compare(geometry, vertex);
  std::printf("vertex against geometry expansion: mean %.4f levels, max %d\n", difference.meanLevels, difference.maxLevels);
  EXPECT_LT(difference.meanLevels, 0.05);
  EXPECT_LT(difference.fractionAbove32, 0.0005);
}

// The Sintel asset (TressFX hair on a glTF head, in centimetres): hair on the head, at the right
// place and scale, as the reference shows.
// The Sintel scene; `absent` names its hair file when ../shared/assets/sintel_lite is not beside
// this checkout (the test is then skipped).
hair::Scene sintelScene(std::string& absent) {
  hair::Scene scene;
  std::string error;
  EXPECT_TRUE(hair::loadScene(std::string(STRANDS_SCENE_DIR) + "/sintel.json", scene, error)) << error;
  std::string hairFile = hair::resolvePath(scene, scene.strands.file);
  absent = std::ifstream(hairFile).good() ? "" : hairFile;
  return scene;
}

TEST(Render, SintelSceneMatchesTheReferenceImage) {
  std::string absent;
  hair::Scene scene = sintelScene(absent);
  if (!absent.empty()) GTEST_SKIP() << "../shared/assets/sintel_lite is absent next to this checkout: " << absent;
  scene.expansion = hair::Expansion::Geometry;
  vk::Rgba8Image image = renderScene(scene);
  expectMatchesReference(image, "sintel");
  EXPECT_GT(coverage(image), 0.2);
}

// The compute rasterizer draws the geometry shader's quads at the same sample positions, with the
// corners on the device's sub-pixel grid and depth planes set up as fixed-function set-up makes
// them, and keeps the nearest per sample, so the images differ only where two depths tie within
// rounding, which the two paths may resolve either way. The tolerances hold it to that: before
// the grid and the planes, the default scene was 0.83-0.85 levels and 0.35-0.42% of pixels over 32
// off (the figures below are of lavapipe on an AMD EPYC, family 23 model 1, 2026-12-22).
struct Tolerance {
  double meanLevels;
  double fractionAbove32;
  double coverage = 0.002; // of the share of pixels that are not background
};

void expectComputeMatchesGeometry(hair::Scene scene, Tolerance tolerance, const char* what) {
  scene.expansion = hair::Expansion::Geometry;
  vk::Rgba8Image geometry = renderScene(scene);
  scene.expansion = hair::Expansion::Compute;
  vk::Rgba8Image compute = renderScene(scene);
  ImageDifference difference = compare(compute, geometry);
  std::string error, actual = std::string(STRANDS_TEST_OUTPUT_DIR) + "/compute_" + what + ".png";
  vk::writePng(actual, compute, error);
  std::printf("compute rasterizer against the geometry shader, %s: mean %.3f levels, %.4f%% of pixels over 32, "
              "max %d\n",
              what, difference.meanLevels, 100.0 * difference.fractionAbove32, difference.maxLevels);
  EXPECT_LT(difference.meanLevels, tolerance.meanLevels) << "see " << actual;
  EXPECT_LT(difference.fractionAbove32, tolerance.fractionAbove32) << "see " << actual;
  EXPECT_NEAR(coverage(compute), coverage(geometry), tolerance.coverage);
}

// Measured: mean 0.067 levels, 0.0039% of pixels over 32.
TEST(Render, ComputeRasterizerMatchesTheGeometryShader) {
  expectComputeMatchesGeometry(hair::defaultScene(), {0.25, 0.0005}, "default");
}

// A glTF head and TressFX hair. Measured: mean 0.039 levels, 0.0023% over 32.
TEST(Render, ComputeRasterizerMatchesTheGeometryShaderOnSintel) {
  std::string absent;
  hair::Scene scene = sintelScene(absent);
  if (!absent.empty()) GTEST_SKIP() << "../shared/assets/sintel_lite is absent next to this checkout: " << absent;
  expectComputeMatchesGeometry(scene, {0.25, 0.001}, "sintel");
}

// One sample per pixel (the single-sample resolve): a tie resolved the other way changes a whole
// pixel, not a quarter of it. Measured: mean 0.025 levels, 0.0093% over 32.
TEST(Render, ComputeRasterizerMatchesTheGeometryShaderWithoutMsaa) {
  hair::Scene scene = hair::defaultScene();
  scene.msaa = 1;
  expectComputeMatchesGeometry(scene, {0.25, 0.001}, "one_sample");
}

// Strands twenty times wider than the default scene's, about 14 pixels at the root here, so that
// a column's span is longer than the raster pass's runs of 32 / samples pixels (8 at 4x; lavapipe
// offers 1 and 4 samples). Measured: mean 0.251 levels, 0.0285% over 32.
TEST(Render, ComputeRasterizerMatchesTheGeometryShaderWithWideStrands) {
  hair::Scene scene = hair::defaultScene();
  scene.strands.count = 1500;
  scene.material.rootWidthMeters *= 20.0;
  scene.material.tipWidthMeters *= 20.0;
  expectComputeMatchesGeometry(scene, {0.5, 0.002}, "wide_strands");
}

// A close-up of strands ten times the default width: segments hundreds of pixels long and wide,
// whose walks lavapipe would cut short (it ends a shader invocation's loops after 65535 passes);
// the raster pass defers them to the chunk pass in boxes. Without that: mean 6.3 levels here (and
// at 1280x720 with a 20-degree view, 20.4 levels and 29% of pixels over 32, the nearest strand
// mostly missing). Measured: mean 0.094 levels, none over 32. The dark hair lies near the
// background test's threshold, so coverage moves by 0.4% with differences of 2 levels.
hair::Scene closeUpScene() {
  hair::Scene scene = hair::defaultScene();
  scene.strands.count = 300;
  scene.material.rootWidthMeters *= 10.0;
  scene.material.tipWidthMeters *= 10.0;
  scene.camera.eye = {0.16, -0.06, -0.05};
  scene.camera.target = {0.0, -0.12, 0.0};
  scene.camera.fovYDegrees = 8.0;
  return scene;
}

TEST(Render, ComputeRasterizerMatchesTheGeometryShaderInACloseUp) {
  expectComputeMatchesGeometry(closeUpScene(), {1.0, 0.005, 0.01}, "close_up");
}

// The loop probe catches what the walk budget is there to prevent: the same close-up with no walk
// deferred (a budget of 0) has walks lavapipe cuts short, and the probe must count them and say so
// in the message `strands render` prints.
TEST(Render, TheLoopProbeCountsTheWalksTheDeviceCutShort) {
  hair::Scene scene = closeUpScene();
  scene.expansion = hair::Expansion::Compute;
  scene.width = 480;
  scene.height = 270;
  app::App app;
  ASSERT_TRUE(startValidated(app, scene));
  if (app.context.loopPassLimit == 0) {
    app::destroyApp(app);
    GTEST_SKIP() << "the device ends no loops early: it has no probe";
  }
  app.renderer.walkBudget = 0; // every walk in place, however long
  app::renderOffscreen(app, 90); // the hair hanging, as renderScene renders it
  std::string cut = app::loopLimitError(app);
  uint32_t counted = hair::loopProbeCuts(app.renderer.loopProbe);
  app::destroyApp(app);
  EXPECT_GT(counted, 0u);
  EXPECT_NE(cut.find("compute rasterizer invocation"), std::string::npos) << cut;
  EXPECT_NE(cut.find("stops an invocation's loops after 65535 passes"), std::string::npos) << cut;
  EXPECT_EQ(cut.find("simulation"), std::string::npos) << "the simulation was not cut: " << cut;
  EXPECT_EQ(vk::validationMessageCount(), 0u);
  std::printf("walks in place: %u invocations counted; \"%s\"\n", counted, cut.c_str());
}

// Inside the hair, from the default camera moved to a quarter of its distance: the segments by the
// eye project to huge quads, nearer than the near plane or off the screen, of which nothing shows.
// The raster pass had walked them over the screen: 232 walks deferred at 1280x720, more boxes
// than the list of deferred walks then held (16384), and the rest, done in place, cut short (2440
// invocations in the two frames rendered, the loop probe counted; the cut parts lay off the
// screen). It now drops a quad by its bounds: nothing is deferred, the probe counts nothing, and
// the image is the geometry shader's. Measured: mean 0.006 levels, 0.0001% of pixels over 32.
TEST(Render, ComputeRasterizerDropsTheQuadsByTheEye) {
  hair::Scene scene = hair::defaultScene();
  scene.camera.eye = scene.camera.target + (scene.camera.eye - scene.camera.target) * 0.25;
  vk::Rgba8Image images[2];
  for (int i = 0; i < 2; ++i) {
    scene.expansion = i == 0 ? hair::Expansion::Geometry : hair::Expansion::Compute;
    app::App app;
    ASSERT_TRUE(startValidated(app, scene));
    images[i] = app::renderOffscreen(app, 3);
    EXPECT_EQ(app::loopLimitError(app), "");
    if (i == 1) {
      std::vector<uint8_t> bytes = vk::downloadBuffer(app.context, app.renderer.chunks);
      gpu::RasterChunksHeader header;
      std::memcpy(&header, bytes.data(), sizeof(header));
      EXPECT_EQ(header.count, 0u) << "segments deferred";
    }
    app::destroyApp(app);
    EXPECT_EQ(vk::validationMessageCount(), 0u);
  }
  ImageDifference difference = compare(images[1], images[0]);
  std::printf("inside the hair, compute against geometry: mean %.3f levels, %.4f%% of pixels over 32\n",
              difference.meanLevels, 100.0 * difference.fractionAbove32);
  EXPECT_LT(difference.meanLevels, 0.1);
  EXPECT_LT(difference.fractionAbove32, 0.0005);
}

// A device that ends no loops early (a GPU) plans the compute rasterizer without the chunk pass
// and without the list of deferred walks, and binds the tiles in the list's place. Lavapipe runs
// that frame too when told its cap is gone, in a view where no walk is long enough to be deferred
// or cut: the image must be byte for byte the capped frame's, with no validation message.
TEST(Render, WithoutALoopCapTheComputeRasterizerHasNoChunkPass) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Compute;
  scene.width = 480;
  scene.height = 270;
  vk::Rgba8Image capped = renderScene(scene);
  app::App app;
  ASSERT_TRUE(startValidated(app, scene));
  if (app.context.loopPassLimit == 0) { // the app's own plan is already the uncapped one
    EXPECT_FALSE(app.renderer.chunkPipeline);
  } else {
    hair::destroyRenderer(app.context, app.renderer);
    app.context.loopPassLimit = 0;
    app.plan = hair::makePlan(app.scene, app.assets.strands, app.assets.headMesh, app.plan.samples);
    app.renderer =
        hair::createRenderer(app.context, app.plan, app.assets.strands, app.assets.headMesh, app.scene, app.simulation);
  }
  EXPECT_FALSE(app.plan.hasBuffer("raster_chunks"));
  EXPECT_FALSE(app.renderer.chunkPipeline);
  EXPECT_FALSE(app.renderer.chunks.buffer);
  EXPECT_EQ(app.plan.passes.back().dispatchesPerFrame, 4u); // raster, list and the two resolves
  vk::Rgba8Image uncapped = app::renderOffscreen(app, 90);
  app::destroyApp(app);
  EXPECT_EQ(vk::validationMessageCount(), 0u);
  ImageDifference difference = compare(uncapped, capped);
  EXPECT_EQ(difference.maxLevels, 0) << "mean " << difference.meanLevels;
}

// A camera straight above or below its target looks along the up axis: the view must still be a
// rotation, with the target at the centre and the world's x and z along the screen's axes.
// With the compute rasterizer at 4x the head pass renders only the head's box on the screen, and the
// resolve takes the background outside it (the comparisons above hold the image to the geometry
// shader's). The box must hold every point of the head, should be a small part of the target, and
// must be the whole target where a corner of the head's box is behind the eye, and for the
// geometry shader, which draws the strands in that pass.
TEST(Render, TheHeadPassRendersOnlyTheHeadsBox) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Compute;
  app::App app;
  ASSERT_TRUE(startValidated(app, scene));
  glm::dmat4 head = hair::simulationTransform(scene, 0.0);
  hair::View view = app::sceneView(app, scene.camera);
  VkRect2D area = hair::headArea(app.renderer, scene, view, head);
  // Points over the head's sphere, a Fibonacci spiral: each pixel they land on lies in the box
  // (measured: 318x321 pixels at 1280x720, 11.1% of the target: the sphere's outline; the
  // projection of its cube, before, was 401x385).
  int outside = 0;
  for (int i = 0; i < 4000; ++i) {
    double z = 1.0 - (i + 0.5) / 2000.0, ring = std::sqrt(std::max(0.0, 1.0 - z * z)), azimuth = 2.39996323 * i;
    glm::dvec3 surface = scene.head.radiusMeters * glm::dvec3(ring * std::cos(azimuth), ring * std::sin(azimuth), z);
    glm::dvec4 clip = glm::dmat4(view.viewProjection) * head * glm::dvec4(surface, 1.0);
    glm::dvec2 pixel = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * glm::dvec2(scene.width, scene.height);
    outside += pixel.x < area.offset.x || pixel.y < area.offset.y || pixel.x >= area.offset.x + area.extent.width ||
               pixel.y >= area.offset.y + area.extent.height;
  }
  EXPECT_EQ(outside, 0) << "of 4000 points of the head";
  double share = double(area.extent.width) * area.extent.height / (double(scene.width) * scene.height);
  std::printf("the head's area: %ux%u pixels at (%d, %d), %.1f%% of the target\n", area.extent.width,
              area.extent.height, area.offset.x, area.offset.y, 100.0 * share);
  EXPECT_LT(share, 0.2) << "the head's box, " << area.extent.width << "x" << area.extent.height;
  EXPECT_GT(share, 0.02);
  hair::Camera inside = scene.camera; // in the head, looking out
  inside.eye = {0.02, -0.09, 0.0};
  inside.target = {0.5, -0.09, 0.0};
  VkRect2D whole = hair::headArea(app.renderer, scene, app::sceneView(app, inside), head);
  EXPECT_EQ(whole.extent.width, scene.width);
  EXPECT_EQ(whole.extent.height, scene.height);
  app::destroyApp(app);
  scene.expansion = hair::Expansion::Geometry;
  ASSERT_TRUE(startValidated(app, scene));
  whole = hair::headArea(app.renderer, scene, app::sceneView(app, scene.camera), head);
  EXPECT_EQ(whole.extent.width, scene.width);
  EXPECT_EQ(whole.extent.height, scene.height);
  app::destroyApp(app);
  EXPECT_EQ(vk::validationMessageCount(), 0u);
}

// The head pass over the head's box only, and the tiles outside it resolved without head samples,
// change no pixel: the image is byte for byte the one the head pass over the whole target gives,
// where every tile's resolve reads the head's samples. Sintel's mesh head too. The comparisons
// with the geometry shader leave room for depth ties: tiles with head pixels sent to the headless
// resolve (the test of a tile against the box moved 48 pixels in) passed the default scene's
// there, at 0.885 levels, and fail here, at 1.19.
TEST(Render, TheHeadsBoxChangesNoPixel) {
  std::string absent;
  hair::Scene sintel = sintelScene(absent);
  std::vector<std::pair<const char*, hair::Scene>> scenes = {{"default", hair::defaultScene()}};
  if (absent.empty()) scenes.push_back({"sintel", sintel});
  for (auto [name, scene] : scenes) {
    scene.expansion = hair::Expansion::Compute;
    scene.width = 480;
    scene.height = 270;
    vk::Rgba8Image images[2];
    for (int whole = 0; whole < 2; ++whole) {
      app::App app;
      ASSERT_TRUE(startValidated(app, scene));
      app.renderer.wholeHeadArea = whole == 1;
      images[whole] = app::renderOffscreen(app, 30);
      app::destroyApp(app);
      EXPECT_EQ(vk::validationMessageCount(), 0u);
    }
    ImageDifference difference = compare(images[0], images[1]);
    EXPECT_EQ(difference.maxLevels, 0) << name << ": mean " << difference.meanLevels << " levels";
    EXPECT_GT(coverage(images[0]), 0.1);
  }
}

// The segments the sphere head hides are not drawn (strand_quad.glsl hiddenByHead), and that
// changes no pixel: seen from the side, where the head hides the most hair, each of the three ways
// to the pixels draws the image byte for byte as it does with nothing culled. A ball a quarter
// larger than the one inside the head's tessellation culls strands that show, which the comparison
// catches, so the culling is not idle.
TEST(Render, TheSegmentsTheHeadHidesChangeNoPixel) {
  hair::Scene scene = hair::defaultScene();
  scene.camera.eye = {0.16, 0.06, 0.62};
  scene.width = 480;
  scene.height = 270;
  for (hair::Expansion expansion : {hair::Expansion::Compute, hair::Expansion::Geometry, hair::Expansion::Vertex}) {
    scene.expansion = expansion;
    vk::Rgba8Image images[3];
    const double occlusions[3] = {0.0, 1.0, 1.25};
    for (int i = 0; i < 3; ++i) {
      app::App app;
      ASSERT_TRUE(startValidated(app, scene));
      app.renderer.headOcclusion = occlusions[i];
      images[i] = app::renderOffscreen(app, 30);
      app::destroyApp(app);
      EXPECT_EQ(vk::validationMessageCount(), 0u);
    }
    const char* name = hair::expansionName(expansion);
    ImageDifference exact = compare(images[0], images[1]), tooLarge = compare(images[0], images[2]);
    std::printf("%s: culled behind the head's ball, max %d levels; behind one a quarter larger, mean %.3f levels, "
                "%.4f%% of pixels over 32\n",
                name, exact.maxLevels, tooLarge.meanLevels, 100.0 * tooLarge.fractionAbove32);
    EXPECT_EQ(exact.maxLevels, 0) << name << ": mean " << exact.meanLevels << " levels";
    EXPECT_GT(tooLarge.fractionAbove32, 0.0005) << name;
    EXPECT_GT(coverage(images[0]), 0.1) << name;
  }
}

// The sphere head's facets that face away from the eye are not drawn where the facets facing it
// hide them: with the head wholly beyond the near plane (headWhollyBeyondNearPlane), from outside,
// its tessellation being closed and convex. So the image is byte for byte the one with every facet
// drawn, from the default camera and the side; and with the eye in the head, or the near plane
// cutting into it, nothing is culled (checked: culling there too, the inside of the head vanished
// and this test failed).
TEST(Render, TheSphereHeadsFacetsFacingAwayChangeNoPixel) {
  struct Camera {
    const char* name;
    glm::dvec3 eye, target;
    bool culled;
  };
  const hair::Camera standard = hair::defaultScene().camera;
  for (const Camera& camera : {Camera{"default", standard.eye, standard.target, true},
                               Camera{"side", {0.16, 0.06, 0.62}, standard.target, true},
                               Camera{"inside the head", {0.0, 0.0, 0.05}, {0.0, 0.0, -1.0}, false},
                               Camera{"the near plane in the head", {0.0, 0.0, 0.105}, {0.0, 0.0, -1.0}, false}}) {
    for (hair::Expansion expansion : {hair::Expansion::Compute, hair::Expansion::Geometry}) {
      hair::Scene scene = hair::defaultScene();
      scene.motion.kind = hair::AnimationKind::None; // the head stays where the cameras are placed for it
      scene.camera.eye = camera.eye;
      scene.camera.target = camera.target;
      scene.width = 480;
      scene.height = 270;
      scene.expansion = expansion;
      std::string name = std::string(camera.name) + ", " + hair::expansionName(expansion);
      vk::Rgba8Image images[2];
      for (int cull = 0; cull < 2; ++cull) {
        app::App app;
        ASSERT_TRUE(startValidated(app, scene));
        app.renderer.cullHeadBackFaces = cull == 1;
        glm::dmat4 head = hair::simulationTransform(scene, 0.0);
        EXPECT_EQ(hair::headWhollyBeyondNearPlane(app.renderer, scene, app::sceneView(app, scene.camera), head),
                  camera.culled)
            << name;
        images[cull] = app::renderOffscreen(app, 30);
        app::destroyApp(app);
        EXPECT_EQ(vk::validationMessageCount(), 0u) << name;
      }
      ImageDifference difference = compare(images[0], images[1]);
      EXPECT_EQ(difference.maxLevels, 0) << name << ": mean " << difference.meanLevels << " levels";
      EXPECT_GT(coverage(images[0]), 0.01) << name;
    }
  }
}

// The raster pass's workgroups take the segments interleaved (strands_raster.comp.glsl rasterBlock),
// and its invocations loop where the groups are fewer than the segments' blocks. Every segment is
// drawn whatever the group count, and the image does not depend on the order the segments are
// drawn in, so it is byte for byte the same with 1, 3 and 7 rows of 16 groups as with all of them
// (88 rows at 6000 strands). Without the CPU's rounding of the group count to whole rows, which the
// interleave needs, the last blocks of segments went undrawn: this test failed, and the tolerances
// of the comparisons with the geometry shader let it pass (checked).
TEST(Render, TheRasterPassDrawsEverySegmentWhateverItsGroupCount) {
  hair::Scene scene = hair::defaultScene();
  scene.width = 480;
  scene.height = 270;
  scene.expansion = hair::Expansion::Compute;
  vk::Rgba8Image images[4];
  const uint32_t rows[4] = {0, 1, 3, 7};
  for (int i = 0; i < 4; ++i) {
    app::App app;
    ASSERT_TRUE(startValidated(app, scene));
    app.renderer.rasterGroupRows = rows[i];
    images[i] = app::renderOffscreen(app, 10);
    std::string cut = app::loopLimitError(app);
    app::destroyApp(app);
    EXPECT_EQ(vk::validationMessageCount(), 0u);
    EXPECT_EQ(cut, "") << rows[i] << " rows";
  }
  EXPECT_GT(coverage(images[0]), 0.1);
  for (int i = 1; i < 4; ++i) {
    ImageDifference difference = compare(images[0], images[i]);
    EXPECT_EQ(difference.maxLevels, 0) << rows[i] << " rows: mean " << difference.meanLevels << " levels";
  }
}

// The rendering's parts (hair::renderingParts): the compute rasterizer's raster, head and resolve
// passes, with no head pass without a head, and the geometry shader's one render pass not parted.
// A frame's parts are the spans between its rendering's timestamps, in order, so each is positive
// and together they are the frame's rendering time.
TEST(Render, TheRenderingsPartsAddUpToItsFrame) {
  struct Case {
    hair::Expansion expansion;
    hair::HeadShape head;
    std::vector<std::string> parts;
  };
  for (const Case& c : {Case{hair::Expansion::Compute, hair::HeadShape::Sphere, {"raster", "head", "resolve"}},
                        Case{hair::Expansion::Compute, hair::HeadShape::None, {"raster", "resolve"}},
                        Case{hair::Expansion::Geometry, hair::HeadShape::Sphere, {}}}) {
    hair::Scene scene = hair::defaultScene();
    scene.width = 320;
    scene.height = 180;
    scene.expansion = c.expansion;
    scene.head.shape = c.head;
    app::App app;
    ASSERT_TRUE(startValidated(app, scene));
    std::string name =
        hair::expansionName(c.expansion) + std::string(c.head == hair::HeadShape::None ? ", no head" : "");
    EXPECT_EQ(hair::renderingParts(app.renderer), c.parts) << name;
    app::renderOffscreen(app, 4); // the last two frames render
    int rendered = 0;
    for (const app::FrameTimes& times : app.times) {
      if (times.renderingMs < 0.0) {
        EXPECT_TRUE(times.renderingPartsMs.empty()) << name;
        continue;
      }
      ++rendered;
      ASSERT_EQ(times.renderingPartsMs.size(), c.parts.size()) << name;
      double sum = 0.0;
      for (double ms : times.renderingPartsMs) {
        EXPECT_GT(ms, 0.0) << name;
        sum += ms;
      }
      if (!c.parts.empty()) {
        EXPECT_NEAR(sum, times.renderingMs, 1e-9 * times.renderingMs) << name;
      }
    }
    EXPECT_EQ(rendered, 2) << name;
    app::destroyApp(app);
    EXPECT_EQ(vk::validationMessageCount(), 0u) << name;
  }
}

// The ball the head hides strands behind: the largest inside the sphere's tessellation, R cos(5.625
// degrees) times the head's scale, about the head's centre; none where the near plane cuts into the
// head (its facets in front of the ball could be clipped away), with the eye inside it, and without
// a sphere head.
TEST(Render, TheHeadOccludesOnlyWhollyBeyondTheNearPlane) {
  hair::Scene scene = hair::defaultScene();
  app::App app;
  ASSERT_TRUE(startValidated(app, scene));
  // A head moved and twice the size (the scene's transforms are rigid; any similarity serves).
  glm::dmat4 head =
      glm::scale(glm::translate(hair::simulationTransform(scene, 0.3), glm::dvec3(0.01, 0.02, 0.03)), glm::dvec3(2.0));
  glm::dvec3 centre(head[3]);
  auto occluder = [&](glm::dvec3 eye) {
    hair::Camera camera = scene.camera;
    camera.eye = eye;
    camera.target = centre;
    return hair::headOccluder(app.renderer, scene, app::sceneView(app, camera), head);
  };
  const double sphere = 2.0 * scene.head.radiusMeters, near = scene.camera.nearMeters;
  glm::vec4 seen = occluder(centre + glm::dvec3(0.0, 0.0, 0.62));
  EXPECT_NEAR(seen.w, sphere * std::cos(std::acos(-1.0) / 32.0), 1e-6);
  EXPECT_NEAR(glm::distance(glm::dvec3(seen), centre), 0.0, 1e-6);
  // The head's front just beyond the near plane, then just inside it, then the eye in the head.
  EXPECT_GT(occluder(centre + glm::dvec3(sphere + near + 1e-4, 0.0, 0.0)).w, 0.0f);
  EXPECT_EQ(occluder(centre + glm::dvec3(sphere + near - 1e-4, 0.0, 0.0)).w, 0.0f);
  EXPECT_EQ(occluder(centre + glm::dvec3(0.5 * sphere, 0.0, 0.0)).w, 0.0f);
  app::destroyApp(app);
  scene.head.shape = hair::HeadShape::None;
  ASSERT_TRUE(startValidated(app, scene));
  EXPECT_EQ(occluder(centre + glm::dvec3(0.0, 0.0, 0.62)).w, 0.0f);
  app::destroyApp(app);
  EXPECT_EQ(vk::validationMessageCount(), 0u);
}

// Without a head there is no head pass, so the compute rasterizer needs no attachment and its
// samples are its own: on lavapipe, whose attachments offer 1 and 4, its 2- and 8-sample builds
// run too. Each doubling brings the image nearer a reference of 16 samples a pixel, the geometry
// shader at 4x and twice the size, averaged 2x2. Measured (30 frames): mean 3.64, 2.50, 1.73 and
// 1.35 levels from it at 1, 2, 4 and 8 samples; 3.55, 1.83, 0.77 and 0.43% of pixels over 32.
TEST(Render, WithoutAHeadTheComputeRasterizerTakesAnySampleCount) {
  hair::Scene scene = hair::defaultScene();
  scene.head.shape = hair::HeadShape::None;
  scene.expansion = hair::Expansion::Geometry;
  scene.width = 960;
  scene.height = 540;
  const int frames = 30;
  vk::Rgba8Image reference;
  {
    app::App app;
    ASSERT_TRUE(startValidated(app, scene));
    vk::Rgba8Image large = app::renderOffscreen(app, frames);
    app::destroyApp(app);
    reference.width = large.width / 2;
    reference.height = large.height / 2;
    reference.texels.resize(size_t(reference.width) * reference.height * 4);
    for (uint32_t y = 0; y < reference.height; ++y)
      for (uint32_t x = 0; x < reference.width; ++x)
        for (uint32_t c = 0; c < 4; ++c) {
          int sum = 0;
          for (uint32_t k = 0; k < 4; ++k)
            sum += large.texels[((2 * y + k / 2) * large.width + 2 * x + k % 2) * 4 + c];
          reference.texels[(y * reference.width + x) * 4 + c] = uint8_t((sum + 2) / 4);
        }
  }
  scene.expansion = hair::Expansion::Compute;
  scene.width = reference.width;
  scene.height = reference.height;
  ImageDifference previous;
  for (uint32_t samples : {1u, 2u, 4u, 8u}) {
    scene.msaa = samples;
    app::App app;
    ASSERT_TRUE(startValidated(app, scene));
    EXPECT_EQ(uint32_t(app.renderer.target.samples), samples);
    for (const hair::BufferPlan& image : app.plan.images) // only the resolved image and the textures
      EXPECT_TRUE(image.name != "depth" && image.name != "msaa_color") << image.name;
    vk::Rgba8Image image = app::renderOffscreen(app, frames);
    EXPECT_EQ(app::loopLimitError(app), "");
    app::destroyApp(app);
    EXPECT_EQ(vk::validationMessageCount(), 0u);
    ImageDifference difference = compare(image, reference);
    std::printf("%ux against 16 samples a pixel: mean %.3f levels, %.4f%% of pixels over 32\n", samples,
                difference.meanLevels, 100.0 * difference.fractionAbove32);
    EXPECT_GT(coverage(image), 0.1);
    if (samples > 1) { // each doubling takes off at least 15% of the mean and of the share over 32
      EXPECT_LT(difference.meanLevels, 0.85 * previous.meanLevels) << samples << "x";
      EXPECT_LT(difference.fractionAbove32, 0.85 * previous.fractionAbove32) << samples << "x";
    }
    previous = difference;
  }
}

TEST(Render, ACameraLookingStraightDownOrUpHasAView) {
  for (double height : {1.0, -1.0}) {
    hair::Camera camera = hair::defaultScene().camera;
    camera.target = glm::dvec3(0.0);
    camera.eye = glm::dvec3(0.0, height, 0.0);
    glm::mat4 viewProjection = hair::viewProjection(camera, 1280, 720);
    auto ndc = [&](glm::vec3 p) {
      glm::vec4 clip = viewProjection * glm::vec4(p, 1.0f);
      return glm::vec3(clip) / clip.w;
    };
    for (int column = 0; column < 4; ++column)
      for (int row = 0; row < 4; ++row) ASSERT_TRUE(std::isfinite(viewProjection[column][row])) << height;
    glm::vec3 centre = ndc(glm::vec3(0.0f)), side = ndc(glm::vec3(0.1f, 0.0f, 0.0f));
    glm::vec3 ahead = ndc(glm::vec3(0.0f, 0.0f, -0.1f));
    EXPECT_NEAR(centre.x, 0.0f, 1e-6f);
    EXPECT_NEAR(centre.y, 0.0f, 1e-6f);
    EXPECT_NEAR(side.y, 0.0f, 1e-6f) << "x lies along the screen's horizontal axis";
    EXPECT_GT(std::abs(side.x), 0.1f);
    EXPECT_NEAR(ahead.x, 0.0f, 1e-6f) << "z lies along the screen's vertical axis";
    // Looking down, -z is up on the screen (Vulkan's y points down); looking up, -z is down.
    EXPECT_LT(height > 0.0 ? ahead.y : -ahead.y, -0.1f);
  }
}

} // namespace
