// Scene files and the frame plan: the shipped scenes parse, bad scene files get one clear error,
// and the plan holds exactly what each scene needs.
#include "support.h"

#include "app.h"
#include "hair/assets.h"
#include "hair/plan.h"
#include "hair/scene_file.h"
#include "hair/strand_files.h"

#include <algorithm>
#include <fstream>
#include <tuple>

namespace {

using namespace test;

const std::string kScenes = STRANDS_SCENE_DIR;

std::string parseError(const std::string& text) {
  hair::Scene scene;
  std::string error;
  EXPECT_FALSE(hair::parseScene(text, "scene.json", ".", scene, error)) << text;
  return error;
}

TEST(SceneFile, DefaultJsonIsTheBuiltInDefaultScene) {
  hair::Scene scene;
  std::string error;
  ASSERT_TRUE(hair::loadScene(kScenes + "/default.json", scene, error)) << error;
  EXPECT_EQ(hair::sceneToJson(scene), hair::sceneToJson(hair::defaultScene()));
}

TEST(SceneFile, WritingAndReadingASceneIsExact) {
  hair::Scene scene = hair::defaultScene();
  scene.strands.count = 123;
  scene.solver.damping = 0.3;
  scene.colliders.push_back({{0.1, 0.2, 0.3}, 0.05});
  scene.motion.kind = hair::AnimationKind::Keyframes;
  scene.motion.keyframes = {{0.0, {0, 0, 0}, {0, 0, 0}}, {1.0, {0.1, 0, 0}, {0, 90, 0}}};
  scene.material.secondaryLobe = false;
  hair::Scene back;
  std::string error;
  ASSERT_TRUE(hair::parseScene(hair::sceneToJson(scene).dump(), "x.json", ".", back, error)) << error;
  EXPECT_EQ(hair::sceneToJson(back), hair::sceneToJson(scene));
}

TEST(SceneFile, EveryShippedSceneParses) {
  for (const char* name : {"default", "long_hair", "pendulum", "sintel"}) {
    hair::Scene scene;
    std::string error;
    EXPECT_TRUE(hair::loadScene(kScenes + "/" + name + ".json", scene, error)) << error;
  }
}

TEST(SceneFile, BadScenesGetOneClearError) {
  EXPECT_EQ(parseError("{\"strands\": {\"count\": 3,}}"),
            "scene.json: not valid JSON at line 1, column 25: syntax error while parsing object key - unexpected '}'; "
            "expected string literal");
  EXPECT_EQ(parseError("[1, 2]"), "scene.json: must be a JSON object (got [1,2])");
  EXPECT_EQ(parseError("{\"strand\": {}}"), "scene.json: strand: unknown field");
  EXPECT_EQ(parseError("{\"strands\": {\"cuont\": 3}}"), "scene.json: strands.cuont: unknown field");
  EXPECT_EQ(parseError("{\"strands\": {\"count\": -3}}"),
            "scene.json: strands.count: must be an integer from 1 to 33554432 (got -3)");
  EXPECT_EQ(parseError("{\"strands\": {\"count\": \"many\"}}"),
            "scene.json: strands.count: must be an integer from 1 to 33554432 (got \"many\")");
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": 0}}"),
            "scene.json: solver.dt: must be at least 1e-06 and at most 1 (got 0)");
  EXPECT_EQ(parseError("{\"solver\": {\"max_substep\": 1e-5}}"),
            "scene.json: solver.max_substep: a frame of 0.0166667 s in substeps of at most 1e-05 s needs 1667 "
            "substeps, more than the limit of 1000");
  EXPECT_EQ(
      parseError("{\"solver\": {\"damping\": 1e999}}"),
      "scene.json: solver.damping: 1e999 at line 1, column 24 is too large for a 64-bit float (largest 1.8e+308)");
  EXPECT_EQ(parseError("{\"solver\": {\"gravity\": [0, -9.81]}}"),
            "scene.json: solver.gravity: must be an array of 3 numbers (got [0,-9.81])");
  EXPECT_EQ(parseError("{\"head\": {\"shape\": \"cube\"}}"),
            "scene.json: head.shape: must be one of \"sphere\", \"mesh\", \"none\" (got \"cube\")");
  EXPECT_EQ(parseError("{\"head\": {\"shape\": \"mesh\"}}"), "scene.json: head.mesh: is required when head.shape is \"mesh\"");
  EXPECT_EQ(parseError("{\"strands\": {\"source\": \"file\"}}"),
            "scene.json: strands.file: is required when strands.source is \"file\"");
  EXPECT_EQ(parseError("{\"colliders\": [{\"radius\": 0}]}"),
            "scene.json: colliders[0].radius: must be greater than 0 and at most 1000 (got 0)");
  EXPECT_EQ(parseError("{\"colliders\": [{\"center\": [0, 0, 0]}]}"), "scene.json: colliders[0].center: unknown field");
  EXPECT_EQ(parseError("{\"animation\": {\"type\": \"keyframes\", \"keyframes\": [{\"time\": 1}, {\"time\": 0.5}]}}"),
            "scene.json: animation.keyframes[1].time: must be later than the previous keyframe's");
  EXPECT_EQ(parseError("{\"animation\": {\"type\": \"keyframes\"}}"),
            "scene.json: animation.keyframes: needs at least one keyframe when animation.type is \"keyframes\"");
  EXPECT_EQ(parseError("{\"strands\": {\"count\": 5000000, \"particles\": 64}}"),
            "scene.json: strands.count: 320000000 particles (count x particles) is more than the limit of 67108864");
  EXPECT_EQ(parseError("{\"strands\": {\"pinned\": 0}}"),
            "scene.json: strands.pinned: must be an integer from 1 to 4096 (got 0)");
  EXPECT_EQ(parseError("{\"strands\": {\"pinned\": 17}}"),
            "scene.json: strands.pinned: must be at most strands.particles (16) (got 17)");
  EXPECT_EQ(parseError("{\"output\": {\"msaa\": 3}}"), "scene.json: output.msaa: must be 1, 2, 4 or 8 (got 3)");
  EXPECT_EQ(
      parseError("{\"output\": {\"expansion\": \"mesh\"}}"),
      "scene.json: output.expansion: must be one of \"auto\", \"geometry\", \"vertex\", \"compute\" (got \"mesh\")");
  EXPECT_EQ(parseError("{\"camera\": {\"eye\": [0, 0, 1], \"target\": [0, 0, 1]}}"),
            "scene.json: camera.target: must differ from camera.eye, by more than rounds to 0");
  // Directions are normalized in double, where these lengths are 0 (and NaN had reached the GPU).
  EXPECT_EQ(parseError("{\"camera\": {\"eye\": [0, 0, 1e-300], \"target\": [0, 0, 0]}}"),
            "scene.json: camera.target: must differ from camera.eye, by more than rounds to 0");
  EXPECT_EQ(parseError("{\"light\": {\"direction\": [1e-300, 0, 0]}}"),
            "scene.json: light.direction: must not be the zero vector, nor so short that its length rounds to 0 "
            "(got [1e-300,0,0])");
  EXPECT_EQ(parseError("{\"strands\": {\"region_axis\": [0, 0, 0]}}"),
            "scene.json: strands.region_axis: must not be the zero vector, nor so short that its length rounds to 0 "
            "(got [0,0,0])");
}

// A value nested thousands deep is refused where the parser reaches the level past the limit, and
// quoting a long value in an error writes out only what the error shows.
TEST(SceneFile, DeepNestingIsRefusedWhileParsing) {
  auto nested = [](size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_EQ(parseError(nested(70000)),
            "scene.json: arrays and objects nest more than 32 levels deep at line 1, column 33");
  EXPECT_EQ(parseError("{\"colliders\": " + nested(100000) + "}"),
            "scene.json: colliders: arrays and objects nest more than 32 levels deep at line 1, column 46");
  EXPECT_EQ(parseError("{\"animation\": {\"keyframes\": [{\"translate\":\n  " + nested(40) + "}]}}"),
            "scene.json: animation.keyframes[0].translate: arrays and objects nest more than 32 levels deep at "
            "line 2, column 31");
  EXPECT_EQ(parseError(nested(32)), "scene.json: must be a JSON object (got [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]...)");
  std::string many = "[1";
  for (int i = 0; i < 1000000; ++i)
    many += ",1";
  EXPECT_EQ(parseError("{\"solver\": {\"gravity\": " + many + "]}}"),
            "scene.json: solver.gravity: must be an array of 3 numbers (got [1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,...)");
  EXPECT_EQ(parseError("{\"strands\": {\"file\": {\"" + std::string(100000, 'x') + "\": 1}}}"),
            "scene.json: strands.file: must be a non-empty string (got {\"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...)");
}

// nlohmann keeps the last of two fields of one name; a scene file names each field once.
TEST(SceneFile, AFieldGivenTwiceIsRefused) {
  EXPECT_EQ(parseError("{\"strands\": {\"count\": 10}, \"strands\": {\"count\": 20}}"),
            "scene.json: strands: is given twice, the second time at line 1, column 28");
  EXPECT_EQ(parseError("{\"strands\": {\"count\": 10, \"count\": 20}}"),
            "scene.json: strands.count: is given twice, the second time at line 1, column 27");
  EXPECT_EQ(parseError("{\"colliders\": [{\"radius\": 0.1},\n  {\"radius\": 0.1, \"radius\": 0.2}]}"),
            "scene.json: colliders[1].radius: is given twice, the second time at line 2, column 19");
  // Escapes spell the same key more than one way; the second is found where its string starts.
  EXPECT_EQ(parseError("{\"a\\u005c\\\"\": 1, \"a\\\\\\\"\": 2}"),
            "scene.json: a\\\": is given twice, the second time at line 1, column 18");
  // The same name in different objects is no repeat.
  EXPECT_EQ(parseError("{\"strands\": {\"count\": 10}, \"head\": {\"count\": 10}}"),
            "scene.json: head.count: unknown field");
}

// A field that must be positive is read as a 32-bit float on the GPU: a value that rounds to 0 or
// to a denormal there passes "greater than 0" in double, so it is refused instead.
TEST(SceneFile, PositiveFieldsMustBeNormalFloats) {
  EXPECT_EQ(parseError("{\"strands\": {\"length\": 1e-300}}"),
            "scene.json: strands.length: 1e-300 is too small for the GPU's 32-bit float (smallest normal 1.2e-38)");
  EXPECT_EQ(parseError("{\"head\": {\"radius\": 1e-300}}"),
            "scene.json: head.radius: 1e-300 is too small for the GPU's 32-bit float (smallest normal 1.2e-38)");
  EXPECT_EQ(parseError("{\"colliders\": [{\"centre\": [0, 0, 0], \"radius\": 1e-300}]}"),
            "scene.json: colliders[0].radius: 1e-300 is too small for the GPU's 32-bit float (smallest normal "
            "1.2e-38)");
  EXPECT_EQ(parseError("{\"material\": {\"root_width\": 1e-40}}"), // a denormal float
            "scene.json: material.root_width: 1e-40 is too small for the GPU's 32-bit float (smallest normal "
            "1.2e-38)");
  EXPECT_EQ(parseError("{\"strands\": {\"length\": 1e300}}"),
            "scene.json: strands.length: must be greater than 0 and at most 100 (got 1e+300)");
  hair::Scene scene;
  std::string error;
  EXPECT_TRUE(hair::parseScene("{\"strands\": {\"length\": 1.2e-38}}", "scene.json", ".", scene, error)) << error;
  EXPECT_EQ(float(scene.strands.lengthMeters), 1.2e-38f);
}

// nlohmann reports a number too large for a double with no position; the error finds it.
TEST(SceneFile, ANumberTooLargeForADoubleIsFoundInTheText) {
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": 1e999}}"),
            "scene.json: solver.dt: 1e999 at line 1, column 19 is too large for a 64-bit float (largest 1.8e+308)");
  EXPECT_EQ(parseError("{\"solver\": {\"gravity\": [0, -1e999, 0]}}"),
            "scene.json: solver.gravity[1]: -1e999 at line 1, column 28 is too large for a 64-bit float (largest "
            "1.8e+308)");
  EXPECT_EQ(parseError("{\"animation\": {\"keyframes\": [{\"time\": 1}, {\"time\":\n 1E+400}]}}"),
            "scene.json: animation.keyframes[1].time: 1E+400 at line 2, column 2 is too large for a 64-bit float "
            "(largest 1.8e+308)");
  EXPECT_EQ(parseError("1" + std::string(400, '0')), "scene.json: 1" + std::string(400, '0') +
                                                         " at line 1, column 1 is too large for a 64-bit float "
                                                         "(largest 1.8e+308)");
}

TEST(SceneFile, AMissingFileIsAnError) {
  hair::Scene scene;
  std::string error;
  EXPECT_FALSE(hair::loadScene("/no/such/scene.json", scene, error));
  EXPECT_EQ(error, "/no/such/scene.json: cannot open the scene file");
}

TEST(SceneFile, KeyframesInterpolateAndLoop) {
  hair::Scene scene;
  scene.motion.kind = hair::AnimationKind::Keyframes;
  scene.motion.keyframes = {{0.0, {0, 0, 0}, {0, 0, 0}}, {2.0, {0.2, 0, 0}, {0, 90, 0}}};
  glm::dmat4 half = hair::headTransform(scene, 1.0);
  EXPECT_NEAR(half[3].x, 0.1, 1e-12);
  glm::dvec3 x = glm::dvec3(half * glm::dvec4(1, 0, 0, 0));
  EXPECT_NEAR(x.x, std::cos(glm::radians(45.0)), 1e-12);
  EXPECT_NEAR(x.z, -std::sin(glm::radians(45.0)), 1e-12);
  EXPECT_NEAR(hair::headTransform(scene, 3.0)[3].x, 0.1, 1e-12); // loops after 2 s
}

hair::FramePlan planFor(const hair::Scene& scene) {
  hair::SceneAssets assets;
  std::string error;
  EXPECT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  return hair::makePlan(scene, assets.strands, assets.headMesh, 4);
}

TEST(FramePlan, DefaultSceneHasCollisionTheHeadSphereAndBothLobes) {
  hair::FramePlan plan = planFor(hair::defaultScene());
  ASSERT_TRUE(plan.pipeline("simulate"));
  EXPECT_EQ(plan.pipeline("simulate")->shaders, std::vector<std::string>{"simulate_colliders.comp"});
  EXPECT_EQ(plan.colliderCount, 1u);
  EXPECT_EQ(plan.bufferBytes("colliders"), 16u);
  EXPECT_EQ(plan.bufferBytes("positions"), 6000u * 16u * 16u);
  EXPECT_EQ(plan.bufferBytes("velocities"), 6000u * 16u * 16u);
  EXPECT_EQ(plan.bufferBytes("segment_indices"), 6000u * 15u * 8u);
  EXPECT_TRUE(plan.pipeline("head_sphere"));
  EXPECT_FALSE(plan.pipeline("head_mesh"));
  EXPECT_FALSE(plan.hasBuffer("mesh_positions"));
  ASSERT_TRUE(plan.pipeline("strands"));
  EXPECT_EQ(plan.pipeline("strands")->constants, (std::vector<std::pair<std::string, uint32_t>>{{"secondary_lobe", 1}}));
}

// DFTL pipelines up to 4 substeps through one sweep: the plan specializes the stage count to the
// scene's substeps, in chunks as even as they can be (at most 4 each), and says whether a frame
// needs more than one chunk; the PBD family steps substeps one at a time and has neither constant.
TEST(FramePlan, DftlStagesFollowTheSubsteps) {
  auto constant = [](const hair::FramePlan& plan, const std::string& name) -> int64_t {
    std::optional<uint32_t> value = plan.pipeline("simulate")->constant(name);
    return value ? int64_t(*value) : -1;
  };
  for (auto [substeps, stages, chunked] :
       {std::tuple{2u, 2, 0}, {3u, 3, 0}, {4u, 4, 0}, {5u, 3, 1}, {7u, 4, 1}, {8u, 4, 1}, {9u, 3, 1}, {13u, 4, 1}}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.substeps = substeps;
    hair::FramePlan plan = planFor(scene);
    EXPECT_EQ(constant(plan, "stages"), stages) << substeps;
    EXPECT_EQ(constant(plan, "chunked"), chunked) << substeps;
  }
  hair::Scene scene = hair::defaultScene();
  scene.solver.frameSeconds = 1.0 / 20.0; // 50 ms frames take 6 substeps of at most 1/120 s
  EXPECT_EQ(planFor(scene).substeps, 6u);
  EXPECT_EQ(constant(planFor(scene), "stages"), 3);
  EXPECT_EQ(constant(planFor(scene), "chunked"), 1);
  scene.solver.method = hair::SolverMethod::Xpbd;
  EXPECT_EQ(constant(planFor(scene), "stages"), -1);
  EXPECT_EQ(constant(planFor(scene), "chunked"), -1);
}

// Memory per particle, from the plan: 64 B for every solver.
TEST(FramePlan, ReportsTheMemoryPerParticle) {
  hair::Scene scene = hair::defaultScene();
  // Positions and velocities (vec4), tangents (one packed uint), rest lengths (float), the rest pose
  // (vec4) and the renderer's attributes (8 B). Every solver keeps its working arrays (previous positions, XPBD
  // multipliers, Jacobi sums) in the invocation for the frame, so none adds a buffer.
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel,
                                    hair::SolverMethod::PbdJacobi, hair::SolverMethod::Xpbd}) {
    scene.solver.method = method;
    EXPECT_EQ(hair::planToJson(planFor(scene))["bytes_per_particle"], 64.0) << hair::solverName(method);
  }
  scene.solver.simulate = false; // static: positions, tangents and attributes only
  EXPECT_EQ(hair::planToJson(planFor(scene))["bytes_per_particle"], 28.0);
}

TEST(FramePlan, NoColliderMeansNoCollisionCodeAndNoColliderBuffer) {
  hair::Scene scene = hair::defaultScene();
  scene.colliders.clear();
  hair::FramePlan plan = planFor(scene);
  EXPECT_EQ(plan.pipeline("simulate")->shaders, std::vector<std::string>{"simulate.comp"});
  EXPECT_FALSE(plan.hasBuffer("colliders"));
  EXPECT_EQ(plan.colliderCount, 0u);
}

TEST(FramePlan, NoHeadMeansNoHeadPipeline) {
  hair::Scene scene = hair::defaultScene();
  scene.head.shape = hair::HeadShape::None;
  hair::FramePlan plan = planFor(scene);
  EXPECT_FALSE(plan.pipeline("head_sphere"));
  EXPECT_FALSE(plan.pipeline("head_mesh"));
  EXPECT_EQ(plan.passes.back().pipelines, std::vector<std::string>{"strands"});
}

TEST(FramePlan, VertexExpansionHasNoGeometryShader) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Vertex;
  EXPECT_EQ(planFor(scene).pipeline("strands")->shaders, (std::vector<std::string>{"strands_quad.vert", "strands.frag"}));
  scene.expansion = hair::Expansion::Geometry;
  EXPECT_EQ(planFor(scene).pipeline("strands")->shaders,
            (std::vector<std::string>{"strands.vert", "strands.geom", "strands.frag"}));
}

// DFTL resolves the creases of overlapping spheres only where two overlap (the neck and shoulder
// spheres do; the head alone, or two spheres apart, compile the crease code out), past 16 spheres
// too, where each is taken in turn; and looks past a crease that lies inside a third sphere only
// where three overlap each other.
TEST(FramePlan, CreasesArePlannedOnlyWhereSpheresOverlap) {
  auto creases = [](const hair::Scene& scene) {
    hair::SceneAssets assets;
    std::string error;
    EXPECT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
    hair::FramePlan plan = hair::makePlan(scene, assets.strands, assets.headMesh, 4);
    return plan.pipeline("simulate")->constant("creases").value_or(0u);
  };
  hair::Scene scene = hair::defaultScene();
  EXPECT_EQ(creases(scene), 0u);                                 // the head alone
  scene.colliders.push_back({glm::dvec3(0.0, -0.3, 0.0), 0.05}); // 0.3 m away: apart
  EXPECT_EQ(creases(scene), 0u);
  scene.colliders.back().centre = glm::dvec3(0.0, -0.14, 0.0); // 0.14 < 0.102 + 0.05
  EXPECT_EQ(creases(scene), 1u);
  scene.solver.method = hair::SolverMethod::Xpbd; // DFTL's sweep only
  EXPECT_EQ(creases(scene), 0u);
  scene.solver.method = hair::SolverMethod::Dftl;
  for (int far = 0; far < 15; ++far)
    scene.colliders.push_back({glm::dvec3(1.0 + far, 0.0, 0.0), 0.01});
  EXPECT_EQ(scene.colliders.size(), 17u);
  EXPECT_EQ(creases(scene), 1u);                          // past 16 spheres, taken in turn
  scene.colliders[1].centre = glm::dvec3(0.0, -0.3, 0.0); // 17 spheres, none overlapping
  EXPECT_EQ(creases(scene), 0u);
  scene = hair::defaultScene();
  addShoulders(scene); // the neck overlaps both shoulders, which do not overlap each other
  EXPECT_EQ(creases(scene), 1u);
  scene = hair::defaultScene();
  addSpherePit(scene); // three spheres, each overlapping the other two
  EXPECT_EQ(creases(scene), 2u);
  scene.colliders.back().centre.x = 0.2; // the third now overlaps neither of the others
  EXPECT_EQ(creases(scene), 1u);
}

// The compute rasterizer: three dispatches instead of the strand draw, and with MSAA a fourth, the
// resolve of the tiles away from the head's area; a visibility buffer of one 64-bit key per sample,
// a mark and a list entry per 8 x 8 tile; where the device caps an invocation's loop passes
// (lavapipe's 65535), one more for the deferred walks and room for every segment in their list;
// the single-sample resolve alone where there is no MSAA.
TEST(FramePlan, ComputeRasterizerHasThreeDispatchesAKeyPerSampleAndTwoWordsPerTile) {
  hair::Scene scene = hair::defaultScene();
  scene.expansion = hair::Expansion::Compute;
  hair::SceneAssets assets;
  std::string error;
  ASSERT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  hair::FramePlan uncapped = hair::makePlan(scene, assets.strands, assets.headMesh, 4);
  EXPECT_EQ(uncapped.passes.back().pipelines,
            (std::vector<std::string>{"head_sphere", "strands_raster", "strands_list", "strands_resolve",
                                      "strands_resolve_headless"}));
  EXPECT_EQ(uncapped.passes.back().dispatchesPerFrame, 4u);
  EXPECT_FALSE(uncapped.pipeline("strands_raster_chunks"));
  EXPECT_FALSE(uncapped.hasBuffer("raster_chunks"));
  hair::FramePlan plan = hair::makePlan(scene, assets.strands, assets.headMesh, 4, false, 65535);
  EXPECT_FALSE(plan.pipeline("strands"));
  ASSERT_TRUE(plan.pipeline("strands_raster"));
  ASSERT_TRUE(plan.pipeline("strands_raster_chunks"));
  ASSERT_TRUE(plan.pipeline("strands_resolve"));
  EXPECT_EQ(plan.pipeline("strands_resolve")->shaders, std::vector<std::string>{"strands_resolve.comp"});
  ASSERT_TRUE(plan.pipeline("strands_resolve_headless"));
  EXPECT_EQ(plan.pipeline("strands_resolve_headless")->shaders,
            std::vector<std::string>{"strands_resolve_headless.comp"});
  EXPECT_EQ(plan.passes.back().pipelines,
            (std::vector<std::string>{"head_sphere", "strands_raster", "strands_raster_chunks", "strands_list",
                                      "strands_resolve", "strands_resolve_headless"}));
  EXPECT_EQ(plan.passes.back().drawsPerFrame, 1u);
  EXPECT_EQ(plan.passes.back().dispatchesPerFrame, 5u);
  EXPECT_EQ(plan.bufferBytes("visibility"), uint64_t(scene.width) * scene.height * 4 * 8);
  // 1280 x 720 is 160 x 90 tiles; an eight-word header (two indirect dispatches and two counts).
  EXPECT_EQ(plan.bufferBytes("tiles"), (8 + 2 * 160 * 90) * 4u);
  // A four-word header and room for every segment.
  EXPECT_EQ(plan.bufferBytes("raster_chunks"), (4 + uint64_t(plan.segmentCount)) * 4u);
  // The keys and the tiles are the image's, not the hair's: per strand the plan is the geometry
  // shader's and the list of deferred segments (4 bytes a segment).
  nlohmann::json memory = hair::planToJson(plan);
  uint64_t images = 0;
  for (const hair::BufferPlan& image : plan.images) images += image.bytes;
  EXPECT_EQ(memory["bytes_for_the_image"], images + plan.bufferBytes("visibility") + plan.bufferBytes("tiles"));
  hair::FramePlan single = hair::makePlan(scene, assets.strands, assets.headMesh, 1);
  EXPECT_EQ(single.pipeline("strands_resolve")->shaders, std::vector<std::string>{"strands_resolve_single.comp"});
  EXPECT_FALSE(single.pipeline("strands_resolve_headless")); // the head pass renders the whole target
  EXPECT_EQ(single.passes.back().dispatchesPerFrame, 3u);
  EXPECT_EQ(single.bufferBytes("visibility"), uint64_t(scene.width) * scene.height * 8);
  scene.expansion = hair::Expansion::Geometry;
  hair::FramePlan geometry = hair::makePlan(scene, assets.strands, assets.headMesh, 4);
  EXPECT_NEAR(hair::planToJson(geometry)["bytes_per_strand_besides_particles"].get<double>() +
                  double(plan.bufferBytes("raster_chunks")) / plan.strandCount,
              memory["bytes_per_strand_besides_particles"].get<double>(), 1e-9);
  EXPECT_EQ(hair::planToJson(geometry)["bytes_per_strand_besides_particles"],
            hair::planToJson(uncapped)["bytes_per_strand_besides_particles"]);
  EXPECT_FALSE(geometry.hasBuffer("visibility"));
  EXPECT_FALSE(geometry.hasBuffer("tiles"));
  EXPECT_FALSE(geometry.hasBuffer("raster_chunks"));
}

// A device's limits as some GPUs report them (65535 workgroups a dispatch row, the spec's minimum,
// with memory to spare): a scene of more strands than one row of the simulation's workgroups
// covers is refused, and one that fits is not.
TEST(FramePlan, AScenePastTheDevicesDispatchLimitIsRefused) {
  vk::Context context;
  context.properties.limits.maxComputeWorkGroupCount[0] = 65535;
  context.properties.limits.maxStorageBufferRange = 0xFFFFFFFFu;
  context.properties.limits.maxTexelBufferElements = 0xFFFFFFFFu;
  context.memory.memoryHeapCount = 1;
  context.memory.memoryHeaps[0] = {uint64_t(1) << 40, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  hair::FramePlan plan;
  plan.simulate = true;
  plan.strandCount = 5000000;
  std::string error;
  EXPECT_FALSE(app::fitsDevice(context, plan, error));
  EXPECT_EQ(error, "the scene has 5000000 strands, 78125 workgroups of 64, more than the device dispatches at once "
                   "(65535)");
  plan.strandCount = 65535 * 64;
  EXPECT_TRUE(app::fitsDevice(context, plan, error)) << error;
  plan.strandCount = 5000000;
  plan.simulate = false; // a static scene dispatches no simulation
  EXPECT_TRUE(app::fitsDevice(context, plan, error)) << error;
}

// The spec's smallest texel buffer (65536 elements): the simulation reads each strand's record as 3
// texels, so two-particle strands run out of texels before their particles do.
TEST(FramePlan, StrandRecordsPastTheDevicesTexelBufferAreRefused) {
  vk::Context context;
  context.properties.limits.maxComputeWorkGroupCount[0] = 65535;
  context.properties.limits.maxStorageBufferRange = 0xFFFFFFFFu;
  context.properties.limits.maxTexelBufferElements = 65536;
  context.memory.memoryHeapCount = 1;
  context.memory.memoryHeaps[0] = {uint64_t(1) << 40, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT};
  hair::FramePlan plan;
  plan.simulate = true;
  plan.strandCount = 21846;
  plan.particleCount = 2 * 21846;
  std::string error;
  EXPECT_FALSE(app::fitsDevice(context, plan, error));
  EXPECT_EQ(error, "the scene has 21846 strands, 65538 texels of strand records, more than the device's largest "
                   "texel buffer (65536 elements)");
  plan.strandCount = 21845;
  plan.particleCount = 2 * 21845;
  EXPECT_TRUE(app::fitsDevice(context, plan, error)) << error;
}

TEST(FramePlan, WithoutMsaaThereIsNoMultisampledImage) {
  hair::Scene scene = hair::defaultScene();
  hair::SceneAssets assets;
  std::string error;
  ASSERT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  auto has = [](const hair::FramePlan& plan, const std::string& name) {
    for (const hair::BufferPlan& image : plan.images)
      if (image.name == name) return true;
    return false;
  };
  EXPECT_TRUE(has(hair::makePlan(scene, assets.strands, assets.headMesh, 4), "msaa_color"));
  EXPECT_FALSE(has(hair::makePlan(scene, assets.strands, assets.headMesh, 1), "msaa_color"));
}

TEST(FramePlan, SecondaryLobeOffIsCompiledOut) {
  hair::Scene scene = hair::defaultScene();
  scene.material.secondaryLobe = false;
  EXPECT_EQ(planFor(scene).pipeline("strands")->constants,
            (std::vector<std::pair<std::string, uint32_t>>{{"secondary_lobe", 0}}));
}

TEST(FramePlan, AStaticSceneRecordsNoSimulation) {
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.solver.gravity = glm::dvec3(0.0);
  hair::FramePlan plan = planFor(scene);
  EXPECT_FALSE(plan.simulate);
  EXPECT_FALSE(plan.pipeline("simulate"));
  for (const char* name : {"velocities", "strands", "rest_lengths", "colliders"}) EXPECT_FALSE(plan.hasBuffer(name)) << name;
  EXPECT_TRUE(plan.hasBuffer("positions"));
  EXPECT_TRUE(plan.hasBuffer("tangents"));
  ASSERT_EQ(plan.passes.size(), 1u);
  EXPECT_EQ(plan.passes[0].name, "rendering");
  scene.solver.simulate = false; // the explicit switch does the same with gravity on
  scene.solver.gravity = {0, -9.81, 0};
  EXPECT_FALSE(planFor(scene).simulate);
}

TEST(FramePlan, PlanCommandPrintsTheJson) {
  CommandResult result = runStrands("plan --scene '" + kScenes + "/pendulum.json'");
  ASSERT_EQ(result.status, 0) << result.output;
  nlohmann::json plan = nlohmann::json::parse(result.output);
  EXPECT_EQ(plan["strands"], 1);
  EXPECT_EQ(plan["particles"], 2);
  std::vector<std::string> pipelines;
  for (const auto& pipeline : plan["pipelines"]) pipelines.push_back(pipeline["name"]);
  EXPECT_EQ(pipelines, (std::vector<std::string>{"simulate", "strands"}));
  EXPECT_EQ(plan["buffers"][0]["name"], "positions");
  EXPECT_EQ(plan["buffers"][0]["bytes"], 32);
}

TEST(FramePlan, ABadSceneFileFailsTheCommandWithStatusTwoAndWritesNothing) {
  std::string scene = std::string(STRANDS_TEST_OUTPUT_DIR) + "/bad_scene.json";
  std::ofstream(scene) << "{\"solver\": {\"substeps\": 0}}";
  std::string out = std::string(STRANDS_TEST_OUTPUT_DIR) + "/bad_scene.png";
  std::remove(out.c_str());
  CommandResult result = runStrands("render --scene '" + scene + "' --out '" + out + "'");
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.output.find("strands render: " + scene + ": solver.substeps: must be an integer from 1 to 1000 (got 0)"),
            std::string::npos) << result.output;
  EXPECT_FALSE(std::ifstream(out).good());
}

TEST(FramePlan, ABadAssetFailsTheCommandWithStatusTwoAndWritesNothing) {
  std::string dir = STRANDS_TEST_OUTPUT_DIR;
  std::vector<uint8_t> truncated(100, 0); // shorter than a .tfx header
  std::string error;
  ASSERT_TRUE(hair::writeFileBytes(dir + "/truncated.tfx", truncated, error)) << error;
  std::ofstream(dir + "/truncated.json") << "{\"strands\": {\"source\": \"file\", \"file\": \"truncated.tfx\"}}";
  std::string out = dir + "/truncated.png";
  std::remove(out.c_str());
  CommandResult result = runStrands("render --scene '" + dir + "/truncated.json' --out '" + out + "'");
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.output.find("strands render: " + dir + "/truncated.tfx: "), std::string::npos) << result.output;
  EXPECT_FALSE(std::ifstream(out).good());
}

// The mesh emitter: strands grow from a glTF mesh (a 1 m square facing +y, raised to y = 0.5),
// rooted on its surface and pointing along its normal.
TEST(SceneAssets, StrandsGrowOverTheHeadMesh) {
  hair::Mesh square;
  square.positions = {{-0.5f, 0, -0.5f}, {0.5f, 0, -0.5f}, {0.5f, 0, 0.5f}, {-0.5f, 0, 0.5f}};
  square.normals.assign(4, glm::vec3(0, 1, 0));
  square.indices = {0, 2, 1, 0, 3, 2};
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/square.glb";
  std::string error;
  ASSERT_TRUE(hair::writeGltf(path, square, true, error)) << error;
  hair::Scene scene;
  scene.head.shape = hair::HeadShape::Mesh;
  scene.head.mesh = path;
  scene.head.transform.translate = {0, 0.5, 0};
  scene.strands.source = hair::StrandSource::Mesh;
  scene.strands.count = 50;
  scene.strands.regionAxis = {0, 1, 0};
  scene.strands.regionAngleDegrees = 10;
  scene.motion.kind = hair::AnimationKind::None;
  hair::SceneAssets assets;
  ASSERT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  ASSERT_EQ(assets.strands.strandCount(), 50u);
  for (const gpu::Strand& strand : assets.strands.strands) {
    glm::vec4 root = assets.strands.positions[strand.firstParticle];
    glm::vec4 tip = assets.strands.positions[strand.firstParticle + strand.particleCount - 1];
    EXPECT_NEAR(root.y, 0.5, 1e-6);
    EXPECT_LE(std::abs(root.x), 0.5 + 1e-6);
    EXPECT_LE(std::abs(root.z), 0.5 + 1e-6);
    EXPECT_NEAR(tip.y - root.y, scene.strands.lengthMeters, 1e-5);
  }
  hair::FramePlan plan = hair::makePlan(scene, assets.strands, assets.headMesh, 1);
  ASSERT_TRUE(plan.pipeline("head_mesh"));
  EXPECT_EQ(plan.bufferBytes("mesh_positions"), 4u * 16u);
  EXPECT_EQ(plan.bufferBytes("mesh_indices"), 6u * 4u);
  // Facing away from the region: no triangle qualifies, and the error says so.
  scene.strands.regionAxis = {0, -1, 0};
  EXPECT_FALSE(hair::loadSceneAssets(scene, assets, error));
  EXPECT_NE(error.find("strands.region: no head-mesh triangle faces within 10"), std::string::npos) << error;
}

// A .tfx file's pins (inverse mass w = 0): the root, whatever its w, and the vertices right after it
// with w = 0 ride with the head (Strand::pinnedCount, w = 0 on the GPU), the rest keep their w;
// only then does the plan build the simulation with the pins' code. A pin after a free vertex is
// refused, naming the file, strand and vertex, and the command exits with status 2.
TEST(SceneAssets, TfxPinsAreAPrefixOfEachStrand) {
  std::string dir = STRANDS_TEST_OUTPUT_DIR, error;
  hair::StrandFile file;
  for (int s = 0; s < 3; ++s) {
    std::vector<glm::dvec3> strand;
    for (int v = 0; v < 5; ++v)
      strand.push_back({0.01 * s, 0.2 - 0.01 * v, 0.0});
    file.strands.push_back(strand);
  }
  file.inverseMasses = {{0, 0, 0, 1, 1}, {0, 1, 1, 1, 0.5f}, {1, 1, 1, 1, 1}};
  ASSERT_TRUE(hair::writeTfx(dir + "/pins.tfx", file, error)) << error;
  file.inverseMasses[1] = {0, 1, 0, 1, 1};
  ASSERT_TRUE(hair::writeTfx(dir + "/pin_gap.tfx", file, error)) << error;
  std::ofstream(dir + "/pins.json") << R"({"strands": {"source": "file", "file": "pins.tfx"}})";
  std::ofstream(dir + "/pin_gap.json") << R"({"strands": {"source": "file", "file": "pin_gap.tfx"}})";

  hair::Scene scene;
  hair::SceneAssets assets;
  ASSERT_TRUE(hair::loadScene(dir + "/pins.json", scene, error)) << error;
  ASSERT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  ASSERT_EQ(assets.strands.strandCount(), 3u);
  std::vector<uint32_t> pinned;
  std::vector<float> masses;
  for (const gpu::Strand& strand : assets.strands.strands)
    pinned.push_back(strand.pinnedCount);
  for (const glm::vec4& p : assets.strands.positions)
    masses.push_back(p.w);
  EXPECT_EQ(pinned, (std::vector<uint32_t>{3, 1, 1}));
  EXPECT_EQ(masses, (std::vector<float>{0, 0, 0, 1, 1, 0, 1, 1, 1, 0.5f, 0, 1, 1, 1, 1}));
  hair::FramePlan plan = hair::makePlan(scene, assets.strands, assets.headMesh, 1);
  ASSERT_TRUE(plan.pipeline("simulate"));
  const auto& constants = plan.pipeline("simulate")->constants;
  EXPECT_NE(std::find(constants.begin(), constants.end(), std::pair<std::string, uint32_t>{"pinned", 1}),
            constants.end());
  hair::SceneAssets rootsOnly;
  ASSERT_TRUE(hair::loadSceneAssets(hair::defaultScene(), rootsOnly, error)) << error;
  hair::FramePlan defaults = hair::makePlan(hair::defaultScene(), rootsOnly.strands, rootsOnly.headMesh, 1);
  ASSERT_TRUE(defaults.pipeline("simulate"));
  for (const auto& constant : defaults.pipeline("simulate")->constants)
    EXPECT_NE(constant.first, "pinned");

  // strands.pinned: the cap's strands pin that many; a file's at least that many, more where it pins more.
  hair::Scene capScene = hair::defaultScene();
  capScene.strands.count = 10;
  capScene.strands.pinned = 4;
  hair::SceneAssets cap;
  ASSERT_TRUE(hair::loadSceneAssets(capScene, cap, error)) << error;
  for (const gpu::Strand& strand : cap.strands.strands) {
    EXPECT_EQ(strand.pinnedCount, 4u);
    EXPECT_EQ(cap.strands.positions[strand.firstParticle + 3].w, 0.0f);
    EXPECT_EQ(cap.strands.positions[strand.firstParticle + 4].w, 1.0f);
  }
  scene.strands.pinned = 2;
  ASSERT_TRUE(hair::loadSceneAssets(scene, assets, error)) << error;
  pinned.clear();
  for (const gpu::Strand& strand : assets.strands.strands)
    pinned.push_back(strand.pinnedCount);
  EXPECT_EQ(pinned, (std::vector<uint32_t>{3, 2, 2}));

  ASSERT_TRUE(hair::loadScene(dir + "/pin_gap.json", scene, error)) << error;
  EXPECT_FALSE(hair::loadSceneAssets(scene, assets, error));
  std::string expected = dir + "/pin_gap.tfx: strand 1, vertex 2: pinned (inverse mass w = 0) after the free vertex "
                               "1; a strand may pin only its root and the vertices right after it";
  EXPECT_EQ(error, expected);
  CommandResult result = runStrands("plan --scene '" + dir + "/pin_gap.json'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(expected), std::string::npos) << result.output;
}

// Errors found while the scene's assets load name the scene file too, and give numbers as a scene
// spells them.
TEST(SceneAssets, SceneErrorsNameTheSceneFile) {
  std::string dir = STRANDS_TEST_OUTPUT_DIR;
  hair::Mesh point; // every vertex at one point: no triangle has a surface or faces anywhere
  point.positions.assign(4, glm::vec3(0.1f, 0.2f, 0.3f));
  point.indices = {0, 1, 2, 0, 2, 3};
  std::string error;
  ASSERT_TRUE(hair::writeGltf(dir + "/point.glb", point, true, error)) << error;
  std::ofstream(dir + "/point.json") << "{\"strands\": {\"source\": \"mesh\", \"count\": 20}, "
                                        "\"head\": {\"shape\": \"mesh\", \"mesh\": \"point.glb\"}}";
  std::ofstream(dir + "/no_mesh.json") << "{\"strands\": {\"source\": \"mesh\", \"count\": 20}, "
                                          "\"head\": {\"shape\": \"sphere\"}}";
  auto assetError = [](const std::string& path) {
    hair::Scene scene;
    hair::SceneAssets assets;
    std::string error;
    EXPECT_TRUE(hair::loadScene(path, scene, error)) << error;
    EXPECT_FALSE(hair::loadSceneAssets(scene, assets, error)) << path;
    return error;
  };
  EXPECT_EQ(assetError(dir + "/point.json"),
            dir + "/point.json: strands.region: no head-mesh triangle faces within 72 degrees of the region axis");
  EXPECT_EQ(assetError(dir + "/no_mesh.json"), dir + "/no_mesh.json: strands.source: \"mesh\" grows strands over "
                                                     "the head mesh, but head.shape is not \"mesh\"");
  CommandResult result = runStrands("plan --scene '" + dir + "/point.json'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("strands plan: " + dir + "/point.json: strands.region: "), std::string::npos)
      << result.output;
}

} // namespace
