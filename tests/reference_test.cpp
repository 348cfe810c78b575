// CPU tests: the reference step (double, and the float one the CPU baseline runs), the pendulum period, the emitter and textures.
#include "support.h"

#include "hair/textures.h"
#include "hair/unit_vector.h"
#include "stats.h"

#include <cmath>

namespace {

using namespace test;

double referencePendulumPeriod(double length, double angle, uint32_t substeps) {
  Pendulum pendulum = makePendulum(length, angle, 1.0 / 60.0, substeps);
  hair::ReferenceState state = hair::referenceInitialState(pendulum.set);
  std::vector<double> x;
  for (uint64_t frame = 0; frame < 360; ++frame) { // 6 s, about 6.5 periods
    for (const hair::StepInput& step : hair::frameSteps(pendulum.scene, frame))
      hair::referenceStep(state, pendulum.set, step, {});
    x.push_back(state.positions[1].x);
  }
  return measuredPeriod(x, pendulum.scene.solver.frameSeconds);
}

// A one-segment strand is a simple pendulum. FTL's projection loses a little energy each step, so
// the amplitude decays and the period shortens with it: a first-order error in the step. At 16
// substeps of a 60 Hz frame (960 Hz) it is within 0.5%, and halving the step shrinks it.
// The packed tangent: every direction, the axes and the octahedron's folds included, comes back
// within 1e-4 rad (16-bit snorms on the octahedral map: the worst seen is 6.4e-5 rad).
TEST(UnitVector, PackedTangentsRoundTripWithin1e4Radians) {
  std::vector<glm::vec3> directions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1},
                                       glm::normalize(glm::vec3(1, 1, -1)), glm::normalize(glm::vec3(-1, -1, -1e-7f))};
  uint32_t seed = 12345;
  auto uniform = [&seed] {
    seed = seed * 1664525u + 1013904223u;
    return float(seed >> 8) / float(1u << 24) * 2.0f - 1.0f;
  };
  for (int i = 0; i < 100000; ++i) {
    glm::vec3 d(uniform(), uniform(), uniform());
    if (glm::length(d) > 1e-3f) directions.push_back(glm::normalize(d));
  }
  double worst = 0.0;
  for (const glm::vec3& d : directions) {
    glm::dvec3 back = glm::dvec3(hair::unpackUnitVector(hair::packUnitVector(d)));
    double angle = std::atan2(glm::length(glm::cross(back, glm::dvec3(d))), glm::dot(back, glm::dvec3(d))); // acos is ill-conditioned here
    worst = std::max(worst, angle);
    EXPECT_NEAR(glm::length(back), 1.0, 1e-6);
  }
  EXPECT_LT(worst, 1e-4);
  std::printf("packed unit vectors: worst round-trip angle %.3g rad over %zu directions\n", worst, directions.size());
}

TEST(Reference, OneSegmentStrandSwingsWithThePendulumPeriod) {
  const double length = 0.2, angle = glm::radians(30.0);
  double exact = exactPendulumPeriod(length, 9.81, angle);
  double coarse = referencePendulumPeriod(length, angle, 8);
  double fine = referencePendulumPeriod(length, angle, 16);
  std::printf("pendulum period: exact %.5f s, 8 substeps %.5f s, 16 substeps %.5f s\n", exact, coarse, fine);
  EXPECT_NEAR(fine / exact, 1.0, 5e-3);
  EXPECT_LT(std::abs(fine - exact), 0.6 * std::abs(coarse - exact)) << "the error does not shrink with the step";
}

// Follow-the-leader keeps every segment at its rest length by construction, collisions included.
TEST(Reference, SegmentLengthsArePreservedToDoubleRounding) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 64);
  hair::ReferenceState state = hair::referenceInitialState(set);
  double worst = 0.0;
  for (uint64_t frame = 0; frame < 120; ++frame)
    for (const hair::StepInput& step : hair::frameSteps(scene, frame)) {
      hair::referenceStep(state, set, step, scene.colliders);
      worst = std::max(worst, maxStretch(state.positions, set));
    }
  EXPECT_LT(worst, 1e-12);
}

// No free particle ends a step inside the collider (the projection inside the sweep).
TEST(Reference, NoParticleEndsInsideTheHeadSphere) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 128);
  hair::ReferenceState state = hair::referenceInitialState(set);
  double deepest = 0.0;
  for (uint64_t frame = 0; frame < 120; ++frame)
    for (const hair::StepInput& step : hair::frameSteps(scene, frame)) {
      hair::referenceStep(state, set, step, scene.colliders);
      for (const gpu::Strand& strand : set.strands)
        for (uint32_t i = 1; i < strand.particleCount; ++i) {
          glm::dvec3 centre = glm::dvec3(step.headTransform[3]); // the collider is centred on the head
          double radius = double(float(scene.colliders[0].radiusMeters));
          double depth = radius - glm::length(state.positions[strand.firstParticle + i] - centre);
          deepest = std::max(deepest, depth);
        }
    }
  EXPECT_LT(deepest, 1e-12) << "deepest penetration " << deepest << " m";
}

// Without the collider, strands fall through: the collision test above is not vacuous.
TEST(Reference, WithoutTheColliderStrandsFallThroughTheHead) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 128);
  hair::ReferenceState state = hair::referenceInitialState(set);
  uint32_t inside = 0;
  for (uint64_t frame = 0; frame < 60; ++frame)
    for (const hair::StepInput& step : hair::frameSteps(scene, frame)) hair::referenceStep(state, set, step, {});
  glm::dvec3 centre = glm::dvec3(hair::headTransform(scene, 1.0)[3]);
  for (const glm::dvec3& p : state.positions) inside += glm::length(p - centre) < scene.head.radiusMeters * 0.99;
  EXPECT_GT(inside, 100u);
}

// The CPU baseline steps the reference in float, the GPU's precision: the same algorithm. Frame by
// frame from the double state (hair is chaotic, so whole trajectories part), for DFTL and XPBD in
// the default scene, the float step agrees with the double one to 1e-5 of the strand length at
// every particle, as the GPU does (measured: 2.0e-7 m and 2.8e-7 m).
TEST(Reference, TheFloatStepIsTheDoubleStep) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.bending = method == hair::SolverMethod::Xpbd;
    hair::StrandSet set = capSet(scene, 128);
    hair::ReferenceState state = hair::referenceInitialState(set);
    double worst = 0.0;
    for (uint64_t frame = 0; frame < 40; ++frame) {
      hair::BasicReferenceState<float> single = hair::referenceInitialState<float>(set);
      for (size_t i = 0; i < state.positions.size(); ++i) {
        single.positions[i] = glm::vec3(state.positions[i]);
        single.velocities[i] = glm::vec3(state.velocities[i]);
      }
      for (const hair::StepInput& step : hair::frameSteps(scene, frame)) {
        hair::referenceStep(state, set, step, scene.colliders);
        hair::referenceStep(single, set, step, scene.colliders);
      }
      for (size_t i = 0; i < state.positions.size(); ++i)
        worst = std::max(worst, glm::length(glm::dvec3(single.positions[i]) - state.positions[i]));
    }
    EXPECT_LT(worst / scene.strands.lengthMeters, 1e-5) << "worst difference " << worst << " m";
    std::printf("%s: float against double, worst per-frame difference %.3g m\n",
                method == hair::SolverMethod::Dftl ? "dftl" : "xpbd", worst);
  }
}

// The default scene has the stated shape: counts, lengths, roots on the head, pinned roots.
TEST(Emitter, SphereCapGrowsTheStatedStrands) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = hair::growSphereCap(scene.strands, scene.head.radiusMeters, glm::dmat4(1.0));
  ASSERT_EQ(set.strandCount(), 6000u);
  ASSERT_EQ(set.particleCount(), 6000u * 16u);
  glm::dvec3 axis = glm::normalize(scene.strands.regionAxis);
  double minCos = std::cos(glm::radians(scene.strands.regionAngleDegrees));
  for (const gpu::Strand& strand : set.strands) {
    glm::dvec3 root = glm::dvec3(set.positions[strand.firstParticle]);
    EXPECT_NEAR(glm::length(root), scene.head.radiusMeters, 1e-6);
    EXPECT_GE(glm::dot(glm::normalize(root), axis), minCos - 1e-6);
    EXPECT_EQ(set.positions[strand.firstParticle].w, 0.0f);
    double length = 0.0;
    for (uint32_t i = 1; i < strand.particleCount; ++i) length += set.restLengths[strand.firstParticle + i];
    EXPECT_NEAR(length, scene.strands.lengthMeters, 1e-6);
  }
}

TEST(Textures, AreDeterministicAndFollowTheSeed) {
  hair::MaterialSettings material;
  std::vector<uint8_t> a = hair::makeStrandTexture(material);
  EXPECT_EQ(a, hair::makeStrandTexture(material));
  material.textureSeed = 2;
  EXPECT_NE(a, hair::makeStrandTexture(material));
  // Shift channels hold the configured shifts, remapped to [0, 1]: their mean is near 0.5 + shift/2.
  double mean1 = 0.0, mean2 = 0.0;
  for (size_t i = 0; i < a.size(); i += 4) mean1 += a[i + 1] / 255.0, mean2 += a[i + 2] / 255.0;
  mean1 /= a.size() / 4, mean2 /= a.size() / 4;
  hair::MaterialSettings defaults;
  EXPECT_NEAR(mean1, 0.5 + 0.5 * defaults.primaryShift, 0.01);
  EXPECT_NEAR(mean2, 0.5 + 0.5 * defaults.secondaryShift, 0.01);
}

TEST(Stats, QuantilesInterpolateBetweenOrderStatistics) {
  std::vector<double> samples = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(app::median(samples), 3.0);
  EXPECT_DOUBLE_EQ(app::quantile(samples, 0.95), 4.8);
  EXPECT_TRUE(std::isnan(app::median({})));
}

} // namespace
