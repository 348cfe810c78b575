// The stability matrix of docs/NUMERICS.md ("Stiff and extreme cases"): every case of the table
// as a GPU test with a pass criterion, on the device the loader offers (lavapipe in CI) with
// validation on (the fixture fails a test on any validation message). Each case runs its guard and,
// where the table names a failure, the same case with `solver.guards = false` to show what the
// guard prevents. Small strand counts keep the whole file fast. Every tolerance has the figure
// measured on lavapipe (llvmpipe, LLVM 15, Mesa 22.3.6) next to it; the margin is for other
// CPUs' and GPUs' float rounding.
#include "support.h"

#include "app.h"

#include "hair/metrics.h"
#include "hair/plan.h"
#include "hair/scene_file.h"
#include "hair/strand_files.h"
#include "vk/resources.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

namespace {

using namespace test;

class Stability : public GpuTest {};
class FrameRate : public GpuTest {};

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Strands grown on the head's cap, in simulation space (as loadSceneAssets places them), so that a
// head kilometres out gets the same numbers as one at the origin.
hair::StrandSet capSet(const hair::Scene& scene, uint32_t strands) {
  hair::StrandSettings settings = scene.strands;
  settings.count = strands;
  return hair::growSphereCap(settings, scene.head.radiusMeters, hair::simulationTransform(scene, 0.0));
}

hair::Simulation simulationFor(const vk::Context& context, const hair::Scene& scene, const hair::StrandSet& set,
                               bool diagnostics = false) {
  return hair::createSimulation(context, hair::makePlan(scene, set, hair::Mesh{}, 1, diagnostics), set,
                                scene.colliders);
}

bool isFinite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

uint64_t nonFiniteCount(const std::vector<glm::vec4>& values) {
  uint64_t count = 0;
  for (const glm::vec4& v : values) count += !isFinite(glm::dvec3(glm::vec3(v)));
  return count;
}

// Largest |l/l0 - 1| over the segments with a rest length (zero-length segments have no ratio).
double stretchOf(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set) {
  double worst = 0.0;
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 1; i < strand.particleCount; ++i) {
      uint32_t k = strand.firstParticle + i;
      if (set.restLengths[k] <= 0.0f) continue;
      double length = glm::length(positions[k] - positions[k - 1]);
      double stretch = std::abs(length / set.restLengths[k] - 1.0);
      worst = std::max(worst, std::isfinite(stretch) ? stretch : std::numeric_limits<double>::infinity());
    }
  return worst;
}

double maxDifference(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::length(a[i] - b[i]));
  return worst;
}

// The deepest free particle in any collider (head space colliders at the head's transform).
double deepestPenetration(const std::vector<glm::vec4>& positions, const std::vector<hair::SphereCollider>& colliders,
                          const glm::dmat4& head) {
  double deepest = -1e30;
  for (const glm::vec4& p : positions) {
    if (p.w == 0.0f) continue;
    for (const hair::SphereCollider& collider : colliders) {
      glm::dvec3 centre = glm::dvec3(head * glm::dvec4(collider.centre, 1.0));
      deepest = std::max(deepest, collider.radiusMeters - glm::length(glm::dvec3(glm::vec3(p)) - centre));
    }
  }
  return deepest;
}

// A whole run, frame by frame: the worst stretch of any frame, non-finite values, the fastest
// realized frame-to-frame speed and the final state.
struct RunResult {
  double maxStretch = 0.0;
  uint64_t nonFinite = 0; // positions, velocities and tangents, summed over frames
  double maxSpeed = 0.0;  // realized, |x(frame+1) - x(frame)| / frameSeconds
  std::vector<glm::dvec3> final;
  std::vector<glm::vec4> finalTangents;
};

RunResult runScene(const vk::Context& context, const hair::Scene& scene, const hair::StrandSet& set, uint64_t frames) {
  RunResult result;
  hair::Simulation simulation = simulationFor(context, scene, set);
  std::vector<glm::dvec3> previous = toDouble(downloadVec4(context, simulation.positions));
  for (uint64_t frame = 0; frame < frames; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    std::vector<glm::vec4> raw = downloadVec4(context, simulation.positions);
    std::vector<glm::dvec3> positions = toDouble(raw);
    result.maxStretch = std::max(result.maxStretch, stretchOf(positions, set));
    result.nonFinite += nonFiniteCount(raw) + nonFiniteCount(downloadVec4(context, simulation.velocities)) +
                        nonFiniteCount(downloadVec4(context, simulation.tangents));
    result.maxSpeed = std::max(result.maxSpeed, hair::maxRealizedSpeed(previous, positions, scene.solver.frameSeconds));
    previous = positions;
  }
  result.final = previous;
  result.finalTangents = downloadVec4(context, simulation.tangents);
  hair::destroySimulation(context, simulation);
  return result;
}

// The farthest any particle got from its own root, as a fraction of the strand's rest length.
double farthestFromRoot(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set) {
  double worst = 0.0;
  for (const gpu::Strand& strand : set.strands) {
    double length = 0.0;
    for (uint32_t i = 1; i < strand.particleCount; ++i) length += set.restLengths[strand.firstParticle + i];
    if (length <= 0.0) continue;
    for (uint32_t i = 1; i < strand.particleCount; ++i)
      worst = std::max(worst, glm::length(positions[strand.firstParticle + i] - positions[strand.firstParticle]) / length);
  }
  return worst;
}

const char* name(hair::SolverMethod method) { return hair::solverName(method); }

const hair::SolverMethod kAllSolvers[] = {hair::SolverMethod::Dftl, hair::SolverMethod::Ftl,
                                          hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::PbdJacobi,
                                          hair::SolverMethod::Xpbd};

// ---------------------------------------------------------------------------------------------
// 1. Large dt: a 1/10 s frame. The guard splits it into substeps of at most maxSubstepSeconds
// (1/120 s: 12 of them); DFTL stays exact, PBD's stretch stays small. Without the guard the frame is
// one step of 0.1 s (solver.substeps = 1, the literal case of the table) and PBD Gauss-Seidel
// stretches: measured 1.6e-3 guarded against 0.50 unguarded (the ratio, 300x, is asserted >= 10x).
TEST_F(Stability, LargeFrameStepTakesMoreSubstepsAndStaysBounded) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.frameSeconds = 0.1;
    scene.solver.substeps = 1;
    hair::StrandSet set = capSet(scene, 32);
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 12u);
    RunResult guarded = runScene(context, scene, set, 20); // 2 s
    scene.solver.guards = false;
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 1u);
    RunResult unguarded = runScene(context, scene, set, 20);
    std::printf("%s, 1/10 s frame: guarded (12 substeps) stretch %.3g, farthest from root %.4f L, speed %.3g m/s; "
                "unguarded (1 step) stretch %.3g, farthest %.4f L, non-finite %llu\n",
                name(method), guarded.maxStretch, farthestFromRoot(guarded.final, set), guarded.maxSpeed,
                unguarded.maxStretch, farthestFromRoot(unguarded.final, set), (unsigned long long)unguarded.nonFinite);
    EXPECT_EQ(guarded.nonFinite, 0u);
    EXPECT_LE(farthestFromRoot(guarded.final, set), 1.0 + guarded.maxStretch) << name(method);
    if (method == hair::SolverMethod::Dftl) {
      EXPECT_LT(guarded.maxStretch, 1e-5); // measured 2.9e-7
    } else {
      EXPECT_LT(guarded.maxStretch, 0.01) << name(method); // measured PBD 1.6e-3, XPBD 1.6e-3
    }
    if (method == hair::SolverMethod::PbdGaussSeidel) {
      EXPECT_GE(unguarded.maxStretch, 10.0 * guarded.maxStretch) << "the guard should remove most of PBD's stretch";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Many short segments: 128 and 256 particles per strand, every solver, one second of the default
// scene. All finite; DFTL/FTL lengths exact to float precision (segments of 0.94 mm on positions
// near 0.3 m: one float ulp is 3e-8 m, 3e-5 of a segment); PBD and XPBD (one iteration, 4 substeps)
// stretch, growing with N, bounded here.
TEST_F(Stability, ManyShortSegmentsStayFiniteAndBounded) {
  for (uint32_t particles : {128u, 256u})
    for (hair::SolverMethod method : kAllSolvers) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.strands.particlesPerStrand = particles;
      hair::StrandSet set = capSet(scene, 16);
      RunResult run = runScene(context, scene, set, 60);
      std::printf("%u particles, %s: max stretch %.3g, max realized speed %.3g m/s\n", particles, name(method),
                  run.maxStretch, run.maxSpeed);
      EXPECT_EQ(run.nonFinite, 0u) << particles << " " << name(method);
      if (!hair::isPbdFamily(method)) {
        EXPECT_LT(run.maxStretch, 2e-4) << particles << " " << name(method); // measured 128: 2.6e-5, 256: 5.6e-5
      } else {
        EXPECT_LT(run.maxStretch, 0.5) << particles << " " << name(method); // measured up to 0.16 (see the log)
      }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. 10 g: substeps scale with sqrt(g), 7 instead of 4 at a 60 Hz frame; DFTL exact, PBD and XPBD
// stretch bounded (and below the unguarded run at 4 substeps).
TEST_F(Stability, TenGravitiesScaleTheSubsteps) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 4u);
    scene.solver.gravity = {0.0, -98.1, 0.0};
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 7u);
    hair::StrandSet set = capSet(scene, 32);
    RunResult guarded = runScene(context, scene, set, 60);
    scene.solver.guards = false;
    RunResult unguarded = runScene(context, scene, set, 60);
    std::printf("%s, 10 g: stretch %.3g with 7 substeps, %.3g unguarded with 4\n", name(method), guarded.maxStretch,
                unguarded.maxStretch);
    EXPECT_EQ(guarded.nonFinite, 0u);
    if (method == hair::SolverMethod::Dftl) {
      EXPECT_LT(guarded.maxStretch, 1e-5); // measured 3.0e-7
    } else {
      EXPECT_LT(guarded.maxStretch, 0.02) << name(method); // measured 5.3e-3
      EXPECT_LT(guarded.maxStretch, unguarded.maxStretch) << name(method);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Root teleport: the head jumps 1 m in one substep (keyframes 0.1 ms apart). Stepping substep by
// substep: with the guard the strands are back at their rest pose on the head's new pose right
// after the jump, and the motion afterwards is the fall from rest again (no faster than the first
// fall at t = 0); without it the strands are flung at tens of m/s.
TEST_F(Stability, RootTeleportResetsTheStrandsToRest) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd})
    for (bool guards : {true, false}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.solver.guards = guards;
      scene.motion.kind = hair::AnimationKind::Keyframes;
      scene.motion.loop = false;
      scene.motion.keyframes = {{0.0, {0, 0, 0}, {0, 0, 0}},
                                {0.502, {0, 0, 0}, {0, 0, 0}},
                                {0.5021, {1, 0, 0}, {0, 0, 0}},
                                {5.0, {1, 0, 0}, {0, 0, 0}}};
      hair::StrandSet set = capSet(scene, 16);
      hair::Simulation simulation = simulationFor(context, scene, set);
      std::vector<glm::dvec3> previous = toDouble(downloadVec4(context, simulation.positions));
      double speedBefore = 0.0, speedAfter = 0.0, restError = -1.0;
      bool jumped = false;
      for (uint64_t frame = 0; frame < 60; ++frame)
        for (const hair::StepInput& step : hair::frameSteps(scene, frame)) {
          stepOnGpu(context, simulation, {step});
          std::vector<glm::dvec3> positions = toDouble(downloadVec4(context, simulation.positions));
          bool jumpStep = !jumped && step.headTransform[3].x > 0.5;
          double speed = hair::maxRealizedSpeed(previous, positions, step.dtSeconds);
          if (jumpStep) {
            jumped = true;
            restError = 0.0;
            for (size_t k = 0; k < positions.size(); ++k) {
              glm::dvec3 rest = glm::dvec3(step.headTransform * glm::dvec4(glm::dvec3(glm::vec3(set.restPose[k])), 1.0));
              restError = std::max(restError, glm::length(positions[k] - rest));
            }
          } else if (jumped) {
            speedAfter = std::max(speedAfter, std::isfinite(speed) ? speed : 1e30);
          } else {
            speedBefore = std::max(speedBefore, speed);
          }
          previous = positions;
        }
      hair::destroySimulation(context, simulation);
      std::printf("%s, teleport 1 m, guards %s: fastest before %.3g m/s, after %.3g m/s, off the rest pose right after "
                  "the jump by %.3g m\n",
                  name(method), guards ? "on" : "off", speedBefore, speedAfter, restError);
      ASSERT_TRUE(jumped);
      if (guards) {
        EXPECT_LT(restError, 1e-5) << name(method);             // measured 6e-8 (float rounding at x = 1 m)
        EXPECT_LT(speedAfter, 1.02 * speedBefore) << name(method); // measured: equal to 1e-5
      } else {
        EXPECT_GT(speedAfter, 20.0) << name(method); // measured DFTL 34, PBD 240, XPBD 240 m/s
      }
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Fast head shake: yaw of 30 degrees at 6.1 and 12.2 Hz, peaking at 20 and 40 rad/s (no sway),
// for one second. The root is interpolated over the substeps (frameSteps evaluates the head at
// each). DFTL keeps lengths exact; XPBD with 16 substeps keeps stretch bounded; PBD with the
// default 4 substeps is logged for comparison.
TEST_F(Stability, FastHeadShakeStaysBounded) {
  for (double omega : {20.0, 40.0}) {
    hair::Scene scene = hair::defaultScene();
    scene.motion.swayAmplitudeMeters = 0.0;
    scene.motion.frequencyHz = omega / (2.0 * M_PI * glm::radians(scene.motion.yawAmplitudeDegrees));
    hair::StrandSet set = capSet(scene, 32);
    RunResult dftl = runScene(context, scene, set, 60);
    scene.solver.method = hair::SolverMethod::Xpbd;
    scene.solver.substeps = 16;
    RunResult xpbd = runScene(context, scene, set, 60);
    scene.solver.method = hair::SolverMethod::PbdGaussSeidel;
    scene.solver.substeps = 4;
    RunResult pbd = runScene(context, scene, set, 60);
    std::printf("shake %.0f rad/s (%.2f Hz): DFTL stretch %.3g (fastest %.3g m/s), XPBD x16 %.3g, PBD x4 %.3g\n", omega,
                scene.motion.frequencyHz, dftl.maxStretch, dftl.maxSpeed, xpbd.maxStretch, pbd.maxStretch);
    EXPECT_EQ(dftl.nonFinite + xpbd.nonFinite + pbd.nonFinite, 0u);
    EXPECT_LT(dftl.maxStretch, 1e-5) << omega;  // measured 3.6e-7 (20), 4.2e-7 (40)
    EXPECT_LT(xpbd.maxStretch, 0.02) << omega;  // measured 2.0e-3 (20), 6.5e-3 (40)
  }
}

// ---------------------------------------------------------------------------------------------
// 6. A particle at 30 m/s into a sphere. One-segment strands (pendulums of 0.24 m, root pinned, no
// head motion) whose tips are given 30 m/s about the root (0.125 m per 1/240 s substep) toward a
// small sphere (radius 3 cm, about a quarter of a step) sitting on the tip's circle; the eight
// strands put the sphere at eight phases across one step's arc, so the tip's last position before
// the sphere varies. Substep by substep: a step whose chord passes within r/2 of the centre has gone
// through; the tip may not end inside either. Without the guard the tips go through.
struct TunnelResult {
  uint32_t throughs = 0;      // steps that crossed a sphere's core
  double deepest = -1.0;      // deepest tip at the end of a step (metres, > 0 inside)
};

TunnelResult shootIntoSpheres(const vk::Context& context, hair::SolverMethod method, bool guards, double radius) {
  const double length = 0.24, speed = 30.0;
  const uint32_t strands = 8;
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.solver.method = method;
  scene.solver.guards = guards;
  scene.solver.damping = 0.0; // one segment: nothing below the tip to correct it
  scene.colliders.clear();
  hair::StrandSet set;
  std::vector<double> sphereAngles;
  const double step = speed * (scene.solver.frameSeconds / 4) / length; // radians per substep (0.52)
  for (uint32_t s = 0; s < strands; ++s) {
    glm::dvec3 root(0.0, 0.0, 0.5 * s); // far enough apart that each tip meets only its sphere
    hair::addStrand(set, {root, root + glm::dvec3(length, 0.0, 0.0)}, glm::dmat4(1.0));
    double angle = step * (2.5 + (s + 0.5) / strands); // below the x axis, clockwise from +x: 75 to 105 degrees
    sphereAngles.push_back(angle);
    scene.colliders.push_back({root + length * glm::dvec3(std::cos(angle), -std::sin(angle), 0.0), radius});
  }
  hair::Simulation simulation = simulationFor(context, scene, set);
  std::vector<glm::vec4> velocities(set.particleCount(), glm::vec4(0.0f));
  for (uint32_t s = 0; s < strands; ++s) velocities[2 * s + 1] = glm::vec4(0.0f, float(-speed), 0.0f, 0.0f);
  vk::uploadBuffer(context, simulation.velocities, velocities.data(), velocities.size() * sizeof(glm::vec4));
  TunnelResult result;
  std::vector<glm::vec4> previous = downloadVec4(context, simulation.positions);
  for (uint64_t frame = 0; frame < 2; ++frame) // 8 substeps: 240 degrees of swing unobstructed
    for (const hair::StepInput& stepInput : hair::frameSteps(scene, frame)) {
      stepOnGpu(context, simulation, {stepInput});
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      for (uint32_t s = 0; s < strands; ++s) {
        glm::dvec3 from = glm::dvec3(glm::vec3(previous[2 * s + 1])), to = glm::dvec3(glm::vec3(positions[2 * s + 1]));
        glm::dvec3 centre = scene.colliders[s].centre;
        double along = glm::clamp(glm::dot(centre - from, to - from) / std::max(glm::dot(to - from, to - from), 1e-30), 0.0, 1.0);
        double closest = glm::length(from + along * (to - from) - centre);
        result.throughs += closest < 0.5 * radius && glm::length(to - centre) >= radius;
        result.deepest = std::max(result.deepest, radius - glm::length(to - centre));
      }
      previous = positions;
    }
  hair::destroySimulation(context, simulation);
  return result;
}

TEST_F(Stability, FastParticleDoesNotTunnelThroughASphere) {
  for (hair::SolverMethod method : {hair::SolverMethod::Ftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    TunnelResult guarded = shootIntoSpheres(context, method, true, 0.03);
    TunnelResult unguarded = shootIntoSpheres(context, method, false, 0.03);
    std::printf("%s, 30 m/s into r = 3 cm: guarded %u of 8 through, deepest %.3g m; unguarded %u through, deepest %.3g m\n",
                name(method), guarded.throughs, guarded.deepest, unguarded.throughs, unguarded.deepest);
    EXPECT_EQ(guarded.throughs, 0u) << name(method);
    EXPECT_LT(guarded.deepest, 1e-5) << name(method);
    EXPECT_GE(unguarded.throughs, 4u) << name(method);
  }
}

// ---------------------------------------------------------------------------------------------
// 7. Strands starting inside the collider: 16 strands grown inward from the scalp, straight
// through the head's centre (one particle of each exactly on it: normalize(x - centre) = NaN
// without the fallback) and out the far side. DFTL pushes every particle out on the first step with
// exact lengths; every solver stays finite and is out within a few frames.
TEST_F(Stability, StrandsStartingInsideAColliderArePushedOut) {
  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.motion.kind = hair::AnimationKind::None;
    scene.solver.method = method;
    hair::StrandSet cap = capSet(scene, 16), set;
    for (const gpu::Strand& strand : cap.strands) {
      glm::dvec3 normal = glm::normalize(glm::dvec3(glm::vec3(strand.rootLocal)));
      std::vector<glm::dvec3> points;
      for (int i = 0; i < 16; ++i) points.push_back(normal * (scene.head.radiusMeters * (1.0 - i / 5.0)));
      hair::addStrand(set, points, glm::dmat4(1.0));
    }
    hair::Simulation simulation = simulationFor(context, scene, set);
    double stretch = 0.0, depthAfterFirst = 0.0;
    int framesToOut = -1;
    uint64_t nonFinite = 0;
    for (uint64_t frame = 0; frame < 30; ++frame) {
      stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      nonFinite += nonFiniteCount(positions) + nonFiniteCount(downloadVec4(context, simulation.tangents)) +
                   nonFiniteCount(downloadVec4(context, simulation.velocities));
      stretch = std::max(stretch, stretchOf(toDouble(positions), set));
      double depth = deepestPenetration(positions, scene.colliders, glm::dmat4(1.0));
      if (frame == 0) depthAfterFirst = depth;
      if (framesToOut < 0 && depth < 1e-5) framesToOut = int(frame) + 1;
    }
    hair::destroySimulation(context, simulation);
    std::printf("%s, starting through the collider: out after %d frame(s) (depth after the first %.3g m), max stretch %.3g\n",
                name(method), framesToOut, depthAfterFirst, stretch);
    EXPECT_EQ(nonFinite, 0u) << name(method);
    EXPECT_GE(framesToOut, 1) << name(method);
    EXPECT_LE(framesToOut, 3) << name(method); // measured: 1 for every solver
    if (method == hair::SolverMethod::Dftl) {
      EXPECT_LT(stretch, 1e-5); // measured 3.8e-7
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 8. Coincident particles and zero-length segments: a strand with two particles on the same spot
// mid-strand, one whose last two coincide, and one with every particle on the root, among normal
// strands, in the default scene (swinging head, collider). Every solver: no NaN or infinity in
// positions, velocities or tangents, and every tangent a unit vector.
TEST_F(Stability, CoincidentParticlesStayFinite) {
  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.bending = hair::isPbdFamily(method);
    hair::StrandSet cap = capSet(scene, 16), set;
    for (uint32_t s = 0; s < cap.strandCount(); ++s) {
      const gpu::Strand& strand = cap.strands[s];
      std::vector<glm::dvec3> points;
      for (uint32_t i = 0; i < strand.particleCount; ++i) points.push_back(glm::dvec3(glm::vec3(cap.restPose[strand.firstParticle + i])));
      if (s % 4 == 1) points[8] = points[7];                      // a zero-length segment mid-strand
      if (s % 4 == 2) points.back() = points[points.size() - 2]; // at the tip
      if (s % 4 == 3) std::fill(points.begin(), points.end(), points[0]); // all on the root
      hair::addStrand(set, points, hair::simulationTransform(scene, 0.0));
    }
    RunResult run = runScene(context, scene, set, 60);
    double worstUnit = 0.0;
    for (const glm::vec4& t : run.finalTangents) worstUnit = std::max(worstUnit, std::abs(glm::length(glm::dvec3(glm::vec3(t))) - 1.0));
    std::printf("%s, coincident particles: non-finite %llu, worst |tangent| - 1 %.3g\n", name(method),
                (unsigned long long)run.nonFinite, worstUnit);
    EXPECT_EQ(run.nonFinite, 0u) << name(method);
    EXPECT_LT(worstUnit, 1e-5) << name(method); // measured 1.2e-7
  }
}

// ---------------------------------------------------------------------------------------------
// 9. T parallel to V in the geometry shader: a strand pointing straight at the camera (its
// tangent and view vector both exactly +z, so N = V - T (V.T) is exactly zero and the fallback
// perpendicular is taken), four more within a degree of it, and one across the view as a control
// that the image is real. Rendered offscreen through app::App with validation on: every pixel
// outside the strands' projected box (padded by 3 pixels) is the background, the control strand
// is drawn, and no validation message.
TEST_F(Stability, StrandParallelToTheViewLeavesNoArtefacts) {
  hair::StrandFile file;
  const int particles = 16;
  auto strand = [&](glm::dvec3 root, glm::dvec3 direction, double length) {
    std::vector<glm::dvec3> points;
    for (int i = 0; i < particles; ++i) points.push_back(root + direction * (length * i / (particles - 1)));
    file.strands.push_back(points);
  };
  strand({0.0, 0.0, 0.1}, {0.0, 0.0, 1.0}, 0.24); // straight at the camera at (0, 0, 1)
  for (int s = 0; s < 4; ++s) {
    double angle = glm::radians(0.25 * (s + 1)), azimuth = M_PI / 2 * s;
    glm::dvec3 direction(std::sin(angle) * std::cos(azimuth), std::sin(angle) * std::sin(azimuth), std::cos(angle));
    strand(0.1 * direction, direction, 0.24);
  }
  strand({-0.05, -0.05, 0.0}, {1.0, 0.0, 0.0}, 0.1); // across the view
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/parallel_to_view.hair", error;
  ASSERT_TRUE(hair::writeHair(path, file, error)) << error;

  app::AppOptions options;
  options.context.validate = true;
  options.scene = hair::defaultScene();
  hair::Scene& scene = options.scene;
  scene.strands.source = hair::StrandSource::File;
  scene.strands.file = path;
  scene.head.shape = hair::HeadShape::None;
  scene.colliders.clear();
  scene.solver.simulate = false; // static: the tangents stay exactly along +z
  scene.motion.kind = hair::AnimationKind::None;
  scene.camera.eye = {0.0, 0.0, 1.0};
  scene.camera.target = {0.0, 0.0, 0.0};
  scene.width = 160;
  scene.height = 120;
  app::App app;
  ASSERT_EQ(app::createApp(app, options, error), app::Created::Ok) << error;
  vk::Rgba8Image image = app::renderOffscreen(app, 3);
  // The box: every particle projected, padded by half the root width at the nearest particle and 3 px.
  glm::mat4 viewProjection = app::sceneView(app, scene.camera).viewProjection;
  app::destroyApp(app);
  double left = 1e30, right = -1e30, top = 1e30, bottom = -1e30;
  for (const std::vector<glm::dvec3>& points : file.strands)
    for (const glm::dvec3& p : points) {
      glm::vec4 clip = viewProjection * glm::vec4(glm::vec3(p), 1.0f);
      double x = (clip.x / clip.w * 0.5 + 0.5) * image.width, y = (clip.y / clip.w * 0.5 + 0.5) * image.height;
      left = std::min(left, x), right = std::max(right, x), top = std::min(top, y), bottom = std::max(bottom, y);
    }
  double pad = 3.0 + 0.5 * scene.material.rootWidthMeters / (1.0 - 0.34) * image.height /
                         (2.0 * std::tan(glm::radians(scene.camera.fovYDegrees) / 2.0));
  const uint8_t* background = &image.texels[0];
  uint64_t outside = 0, inside = 0;
  for (uint32_t y = 0; y < image.height; ++y)
    for (uint32_t x = 0; x < image.width; ++x) {
      const uint8_t* texel = &image.texels[(size_t(y) * image.width + x) * 4];
      bool differs = std::memcmp(texel, background, 3) != 0;
      bool inBox = x + 0.5 >= left - pad && x + 0.5 <= right + pad && y + 0.5 >= top - pad && y + 0.5 <= bottom + pad;
      (inBox ? inside : outside) += differs;
    }
  std::printf("parallel to the view: box x %.1f..%.1f, y %.1f..%.1f (pad %.1f px); %llu pixels drawn inside, %llu outside\n",
              left, right, top, bottom, pad, (unsigned long long)inside, (unsigned long long)outside);
  EXPECT_EQ(outside, 0u);
  EXPECT_GT(inside, 0u); // the control strand (measured 150 pixels drawn in all)
  error.clear();
  vk::writePng(std::string(STRANDS_TEST_OUTPUT_DIR) + "/parallel_to_view.png", image, error);
}

// ---------------------------------------------------------------------------------------------
// 10. Far from the origin: the head's rest pose 1 km and 10 km out. The simulation runs relative
// to the head (simulation space = world - offset), so it is the near-origin run: max stretch the
// same to 1e-5 and the final pose relative to the head within float tolerance (in world float32
// at 10 km one ulp is 1 mm, 6% of a segment).
TEST_F(Stability, FarFromTheOriginMatchesTheRunAtTheOrigin) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    hair::StrandSet set = capSet(scene, 32);
    RunResult origin = runScene(context, scene, set, 60);
    for (glm::dvec3 offset : {glm::dvec3(1000.0, 0.0, 0.0), glm::dvec3(6000.0, -8000.0, 0.0)}) {
      scene.motion.offset = offset;
      hair::StrandSet far = capSet(scene, 32);
      RunResult run = runScene(context, scene, far, 60);
      double pose = maxDifference(run.final, origin.final); // both are head-relative (simulation space)
      std::printf("%s at %.0f m: stretch %.3g (origin %.3g), final pose off by %.3g m\n", name(method),
                  glm::length(offset), run.maxStretch, origin.maxStretch, pose);
      EXPECT_EQ(run.nonFinite, 0u);
      EXPECT_NEAR(run.maxStretch, origin.maxStretch, 1e-5) << glm::length(offset); // measured: equal
      EXPECT_LT(pose, 1e-6) << glm::length(offset);                                 // measured 0
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 11. A NaN injected into one particle (strand 3, particle 5) after 10 frames. With the guard, the
// first substep puts that strand back at its rest pose, the diagnostics count it (nonFinite = 1 for
// that strand only) as does the CPU reference (resets = 1), and every other strand is bit-identical
// to a run without the NaN. Without guards the NaN stays in the strand (its velocities at least),
// and the other strands are still untouched (strands are independent).
TEST_F(Stability, InjectedNanResetsOnlyItsStrand) {
  const uint32_t poisoned = 3, particle = 5;
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd})
    for (bool guards : {true, false}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.solver.guards = guards;
      hair::StrandSet set = capSet(scene, 16);
      hair::Simulation simulation = simulationFor(context, scene, set, true), control = simulationFor(context, scene, set);
      for (uint64_t frame = 0; frame < 10; ++frame) {
        stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
        stepOnGpu(context, control, hair::frameSteps(scene, frame));
      }
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      const gpu::Strand& strand = set.strands[poisoned];
      positions[strand.firstParticle + particle].y = float(kNaN);
      vk::uploadBuffer(context, simulation.positions, positions.data(), positions.size() * sizeof(glm::vec4));
      hair::ReferenceState reference;
      reference.positions = toDouble(positions);
      reference.velocities = toDouble(downloadVec4(context, simulation.velocities));
      reference.tangents.assign(positions.size(), glm::dvec3(0.0));

      // The first substep alone, with the diagnostics written for it.
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, 10);
      hair::StepInput first = steps.front();
      first.writeTangents = true;
      stepOnGpu(context, simulation, {first});
      stepOnGpu(context, control, {first});
      hair::referenceStep(reference, set, first, scene.colliders);
      std::vector<uint8_t> bytes = vk::downloadBuffer(context, simulation.stats);
      std::vector<gpu::StrandStats> stats(set.strandCount());
      std::memcpy(stats.data(), bytes.data(), stats.size() * sizeof(gpu::StrandStats));
      std::vector<glm::dvec3> after = toDouble(downloadVec4(context, simulation.positions));
      double restError = 0.0;
      for (uint32_t i = 0; i < strand.particleCount; ++i) {
        uint32_t k = strand.firstParticle + i;
        glm::dvec3 rest = glm::dvec3(first.headTransform * glm::dvec4(glm::dvec3(glm::vec3(set.restPose[k])), 1.0));
        restError = std::max(restError, isFinite(after[k]) ? glm::length(after[k] - rest) : 1e30);
      }
      uint32_t counted = 0;
      for (const gpu::StrandStats& s : stats) counted += s.nonFinite;

      // Ten more frames; the other strands against the control run.
      for (size_t i = 1; i < steps.size(); ++i) {
        stepOnGpu(context, simulation, {steps[i]});
        stepOnGpu(context, control, {steps[i]});
      }
      for (uint64_t frame = 11; frame < 20; ++frame) {
        stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
        stepOnGpu(context, control, hair::frameSteps(scene, frame));
      }
      std::vector<glm::vec4> p = downloadVec4(context, simulation.positions), v = downloadVec4(context, simulation.velocities);
      std::vector<glm::vec4> c = downloadVec4(context, control.positions);
      uint32_t neighboursChanged = 0, poisonedNonFinite = 0;
      for (uint32_t s = 0; s < set.strandCount(); ++s)
        for (uint32_t i = 0; i < set.strands[s].particleCount; ++i) {
          uint32_t k = set.strands[s].firstParticle + i;
          bool finite = isFinite(glm::dvec3(glm::vec3(p[k]))) && isFinite(glm::dvec3(glm::vec3(v[k])));
          if (s == poisoned) poisonedNonFinite += !finite;
          else neighboursChanged += std::memcmp(&p[k], &c[k], sizeof(glm::vec4)) != 0;
        }
      hair::destroySimulation(context, simulation);
      hair::destroySimulation(context, control);
      std::printf("%s, NaN injected, guards %s: strand off its rest pose by %.3g m after the first substep, counted %u "
                  "(GPU stats) / %u (reference); 10 frames later %u non-finite particles in it, %u changed elsewhere\n",
                  name(method), guards ? "on" : "off", restError, counted, reference.resets, poisonedNonFinite,
                  neighboursChanged);
      EXPECT_EQ(neighboursChanged, 0u) << name(method);
      if (guards) {
        EXPECT_LT(restError, 1e-6) << name(method); // measured 3e-8
        EXPECT_EQ(stats[poisoned].nonFinite, 1u) << name(method);
        EXPECT_EQ(counted, 1u) << name(method);
        EXPECT_EQ(reference.resets, 1u) << name(method);
        EXPECT_EQ(poisonedNonFinite, 0u) << name(method);
      } else {
        EXPECT_EQ(counted, 0u) << name(method);
        EXPECT_GT(poisonedNonFinite, 0u) << name(method);
      }
    }
}

// ---------------------------------------------------------------------------------------------
// 12. Stiff shape at the limit: XPBD with stretch and bending compliance 0 and 32 iterations, the
// head still, two seconds of the straight strands falling onto the head under gravity. Finite,
// lengths kept, and the realized energy never above its start (by more than 1e-3 of the largest
// possible potential drop, sum of m g L).
TEST_F(Stability, RigidXpbdAtTheLimitIsStable) {
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.solver.method = hair::SolverMethod::Xpbd;
  scene.solver.iterations = 32;
  scene.solver.bending = true;
  scene.solver.bendCompliance = 0.0;
  scene.solver.stretchCompliance = 0.0;
  hair::StrandSet set = capSet(scene, 16);
  hair::Simulation simulation = simulationFor(context, scene, set);
  hair::ParticleArrays start = hair::splitParticles(set.positions);
  std::vector<glm::dvec3> previous = start.positions;
  double initial = hair::realizedEnergy(previous, previous, start.inverseMasses, scene.solver.gravity, 1.0);
  double scale = 0.0;
  for (double w : start.inverseMasses) scale += w > 0.0 ? 9.81 * scene.strands.lengthMeters / w : 0.0;
  double worstGain = -1e30, stretch = 0.0, last = 0.0;
  uint64_t nonFinite = 0;
  for (uint64_t frame = 0; frame < 120; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    std::vector<glm::vec4> raw = downloadVec4(context, simulation.positions);
    std::vector<glm::dvec3> positions = toDouble(raw);
    nonFinite += nonFiniteCount(raw) + nonFiniteCount(downloadVec4(context, simulation.velocities));
    stretch = std::max(stretch, stretchOf(positions, set));
    last = hair::realizedEnergy(previous, positions, start.inverseMasses, scene.solver.gravity, scene.solver.frameSeconds);
    worstGain = std::max(worstGain, (last - initial) / scale);
    previous = positions;
  }
  hair::destroySimulation(context, simulation);
  std::printf("rigid XPBD (compliance 0, 32 iterations): max stretch %.3g, energy gain at worst %.3g, at the end %.3g "
              "of sum m g L\n",
              stretch, worstGain, (last - initial) / scale);
  EXPECT_EQ(nonFinite, 0u);
  EXPECT_LT(stretch, 0.01);    // measured 1.1e-3
  EXPECT_LT(worstGain, 1e-3);  // measured: energy only falls (worst gain 0)
}

// ---------------------------------------------------------------------------------------------
// 13. dt of 0, negative or NaN. A scene file with one is rejected with a clear error; a StepInput
// with one that reaches the shader or the CPU reference is skipped: every buffer unchanged (bit for
// bit), no NaN.
TEST_F(Stability, BadTimeStepsAreRejectedAndSkipped) {
  auto parseError = [](const std::string& text) {
    hair::Scene scene;
    std::string error;
    EXPECT_FALSE(hair::parseScene(text, "scene.json", ".", scene, error)) << text;
    return error;
  };
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": 0}}"), "scene.json: solver.dt: must be greater than 0 and at most 1 (got 0)");
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": -0.01}}"),
            "scene.json: solver.dt: must be greater than 0 and at most 1 (got -0.01)");
  EXPECT_NE(parseError("{\"solver\": {\"dt\": NaN}}").find("not valid JSON"), std::string::npos); // JSON has no NaN
  EXPECT_EQ(parseError("{\"solver\": {\"max_substep\": 0}}"),
            "scene.json: solver.max_substep: must be greater than 0 and at most 1 (got 0)");

  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.iterations = 3;
    hair::StrandSet set = capSet(scene, 16);
    hair::Simulation simulation = simulationFor(context, scene, set);
    for (uint64_t frame = 0; frame < 5; ++frame) stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
    std::vector<glm::vec4> velocities = downloadVec4(context, simulation.velocities);
    std::vector<glm::vec4> tangents = downloadVec4(context, simulation.tangents);
    for (double dt : {0.0, -1.0, kNaN}) {
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, 5);
      for (hair::StepInput& step : steps) step.dtSeconds = dt;
      stepOnGpu(context, simulation, steps);
      EXPECT_EQ(downloadVec4(context, simulation.positions), positions) << name(method) << " dt " << dt;
      EXPECT_EQ(downloadVec4(context, simulation.velocities), velocities) << name(method) << " dt " << dt;
      EXPECT_EQ(downloadVec4(context, simulation.tangents), tangents) << name(method) << " dt " << dt;
      hair::ReferenceState reference;
      reference.positions = toDouble(positions);
      reference.velocities = toDouble(velocities);
      reference.tangents = toDouble(tangents);
      for (const hair::StepInput& step : steps) hair::referenceStep(reference, set, step, scene.colliders);
      EXPECT_EQ(reference.positions, toDouble(positions)) << name(method) << " dt " << dt;
      EXPECT_EQ(reference.velocities, toDouble(velocities)) << name(method) << " dt " << dt;
      EXPECT_EQ(reference.resets, 0u);
    }
    hair::destroySimulation(context, simulation);
  }
}

// ---------------------------------------------------------------------------------------------
// 14. Empty and one-particle strands among normal ones (every solver, the default scene): the steps
// run with validation clean, nothing becomes non-finite, and the normal strands are bit-identical
// to a run without the odd ones.
TEST_F(Stability, EmptyAndOneParticleStrandsAreHarmless) {
  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    hair::StrandSet normal = capSet(scene, 16), mixed;
    glm::dmat4 head = hair::simulationTransform(scene, 0.0);
    std::vector<uint32_t> normalFirst; // where each normal strand starts in `mixed`
    hair::addStrand(mixed, {}, head);
    for (uint32_t s = 0; s < normal.strandCount(); ++s) {
      const gpu::Strand& strand = normal.strands[s];
      std::vector<glm::dvec3> points;
      for (uint32_t i = 0; i < strand.particleCount; ++i) points.push_back(glm::dvec3(glm::vec3(normal.restPose[strand.firstParticle + i])));
      if (s % 3 == 0) hair::addStrand(mixed, {}, head);
      if (s % 3 == 1) hair::addStrand(mixed, {points[0]}, head);
      normalFirst.push_back(mixed.particleCount());
      hair::addStrand(mixed, points, head);
    }
    hair::addStrand(mixed, {glm::dvec3(0.0, 0.1, 0.0)}, head);
    hair::addStrand(mixed, {}, head);
    RunResult alone = runScene(context, scene, normal, 30);
    RunResult run = runScene(context, scene, mixed, 30);
    double worst = 0.0;
    for (uint32_t s = 0; s < normal.strandCount(); ++s)
      for (uint32_t i = 0; i < normal.strands[s].particleCount; ++i)
        worst = std::max(worst, glm::length(run.final[normalFirst[s] + i] - alone.final[normal.strands[s].firstParticle + i]));
    std::printf("%s, empty and one-particle strands: non-finite %llu, normal strands differ by %.3g m\n", name(method),
                (unsigned long long)run.nonFinite, worst);
    EXPECT_EQ(run.nonFinite, 0u) << name(method);
    EXPECT_EQ(worst, 0.0) << name(method); // measured: bit-identical
  }
}

// ---------------------------------------------------------------------------------------------
// 15. XPBD bending stiffness follows the compliance, not the iteration or substep count: a clamped
// horizontal cantilever (root and second particle pinned, w = 0; 16 particles, 0.24 m; bending on,
// bendCompliance 1e-7, stretch compliance 0; no collider, still head; dampingPerSecond 4 to settle)
// after 5 s. The tip's sag varies by under 5% over (iterations, substeps) in {(4,4), (16,4), (4,16)}
// with XPBD; PBD (the same compliance in the denominator, no multiplier) varies much more.
double settledSag(const vk::Context& context, hair::SolverMethod method, uint32_t iterations, uint32_t substeps,
                  double* drift) {
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.colliders.clear();
  scene.solver.method = method;
  scene.solver.iterations = iterations;
  scene.solver.substeps = substeps;
  scene.solver.bending = true;
  scene.solver.bendCompliance = 1e-7;
  scene.solver.stretchCompliance = 0.0;
  scene.solver.dampingPerSecond = 4.0;
  hair::StrandSet set;
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 16; ++i) points.push_back(glm::dvec3(0.24 * i / 15.0, 0.0, 0.0));
  hair::addStrand(set, points, glm::dmat4(1.0));
  set.positions[1].w = 0.0f; // clamped: without it the strand pivots freely about the root
  hair::Simulation simulation = simulationFor(context, scene, set);
  double sag = 0.0, earlier = 0.0;
  for (uint64_t frame = 0; frame < 300; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    if (frame == 239 || frame == 299) {
      double y = -double(downloadVec4(context, simulation.positions).back().y);
      (frame == 239 ? earlier : sag) = y;
    }
  }
  hair::destroySimulation(context, simulation);
  *drift = std::abs(sag - earlier) / sag;
  return sag;
}

TEST_F(Stability, XpbdBendingStiffnessIsIndependentOfIterationsAndSubsteps) {
  struct Spread {
    double low = 1e30, high = 0.0;
  };
  Spread xpbd, pbd;
  for (auto [iterations, substeps] : {std::pair{4u, 4u}, std::pair{16u, 4u}, std::pair{4u, 16u}}) {
    double driftX = 0.0, driftP = 0.0;
    double x = settledSag(context, hair::SolverMethod::Xpbd, iterations, substeps, &driftX);
    double p = settledSag(context, hair::SolverMethod::PbdGaussSeidel, iterations, substeps, &driftP);
    std::printf("cantilever, %2u iterations x %2u substeps: tip sag XPBD %.5f m (last-second drift %.2g), PBD %.5f m "
                "(drift %.2g)\n",
                iterations, substeps, x, driftX, p, driftP);
    EXPECT_LT(driftX, 1e-3); // settled (measured < 1e-5)
    xpbd = {std::min(xpbd.low, x), std::max(xpbd.high, x)};
    pbd = {std::min(pbd.low, p), std::max(pbd.high, p)};
  }
  double xpbdSpread = (xpbd.high - xpbd.low) / xpbd.low, pbdSpread = (pbd.high - pbd.low) / pbd.low;
  std::printf("cantilever spread over the grid: XPBD %.3g, PBD %.3g\n", xpbdSpread, pbdSpread);
  EXPECT_LT(xpbdSpread, 0.05);
  EXPECT_GT(pbdSpread, 4.0 * xpbdSpread);
}

// ---------------------------------------------------------------------------------------------
// 16. Frame rate: 30, 60 and 120 Hz frames with the same substep length (1/240 s: 8, 4 and 2
// substeps) give the same state after one second of the default scene's swing. The substeps land
// on the same times, so the runs agree to float rounding (measured: bit-identical).
struct FrameRateCase {
  double hz;
  uint32_t substeps;
};

std::vector<glm::dvec3> afterOneSecond(const vk::Context& context, hair::Scene scene, double hz, uint32_t substeps,
                                       double maxSubstep) {
  scene.solver.frameSeconds = 1.0 / hz;
  scene.solver.substeps = substeps;
  scene.solver.maxSubstepSeconds = maxSubstep;
  EXPECT_EQ(hair::effectiveSubsteps(scene.solver), uint32_t(std::lround(240.0 / hz))) << hz << " Hz";
  hair::StrandSet set = capSet(scene, 32);
  return runScene(context, scene, set, uint64_t(std::lround(hz))).final;
}

TEST_F(FrameRate, SamePoseAt30_60_120HzWithEqualSubsteps) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    std::vector<glm::dvec3> at60 = afterOneSecond(context, scene, 60.0, 4, 1.0 / 120.0);
    double d30 = maxDifference(afterOneSecond(context, scene, 30.0, 8, 1.0 / 120.0), at60);
    double d120 = maxDifference(afterOneSecond(context, scene, 120.0, 2, 1.0 / 120.0), at60);
    std::printf("%s, 1 s at 30/120 Hz against 60 Hz (substeps 8/2/4): max particle difference %.3g / %.3g m\n",
                name(method), d30, d120);
    EXPECT_LT(d30, 1e-6) << name(method);  // measured 0
    EXPECT_LT(d120, 1e-6) << name(method); // measured 0
  }
}

// The same with the automatic limit choosing: substeps = 1 and maxSubstepSeconds = 1/240 give 8, 4
// and 2 substeps.
TEST_F(FrameRate, SamePoseWhenTheSubstepLimitChoosesTheSubsteps) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    std::vector<glm::dvec3> at60 = afterOneSecond(context, scene, 60.0, 1, 1.0 / 240.0);
    double d30 = maxDifference(afterOneSecond(context, scene, 30.0, 1, 1.0 / 240.0), at60);
    double d120 = maxDifference(afterOneSecond(context, scene, 120.0, 1, 1.0 / 240.0), at60);
    std::printf("%s, maxSubstepSeconds 1/240: 30/120 Hz against 60 Hz: max particle difference %.3g / %.3g m\n",
                name(method), d30, d120);
    EXPECT_LT(d30, 1e-6) << name(method);  // measured 0
    EXPECT_LT(d120, 1e-6) << name(method); // measured 0
  }
}

} // namespace

namespace probe {
using namespace test;
class StabilityProbe : public GpuTest {};

void where(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set, double& worst, uint32_t& segment) {
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 1; i < strand.particleCount; ++i) {
      uint32_t k = strand.firstParticle + i;
      double s = std::abs(glm::length(positions[k] - positions[k - 1]) / set.restLengths[k] - 1.0);
      if (s > worst) { worst = s; segment = i; }
    }
}

TEST_F(StabilityProbe, StretchSources) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel})
    for (uint32_t particles : {16u, 128u})
      for (int collider = 0; collider < 3; ++collider) {
        hair::Scene scene = hair::defaultScene();
        scene.solver.method = method;
        scene.strands.particlesPerStrand = particles;
        if (collider == 0) scene.colliders.clear();
        if (collider == 2) scene.colliders[0].radiusMeters = 0.1;
        hair::StrandSettings settings = scene.strands; settings.count = 16;
        hair::StrandSet set = hair::growSphereCap(settings, scene.head.radiusMeters, hair::simulationTransform(scene, 0.0));
        hair::Simulation sim = hair::createSimulation(context, hair::makePlan(scene, set, hair::Mesh{}, 1), set, scene.colliders);
        double worst = 0; uint32_t segment = 0; int worstFrame = -1;
        for (uint64_t f = 0; f < 60; ++f) {
          stepOnGpu(context, sim, hair::frameSteps(scene, f));
          double before = worst;
          where(toDouble(downloadVec4(context, sim.positions)), set, worst, segment);
          if (worst > before) worstFrame = int(f);
        }
        hair::destroySimulation(context, sim);
        std::printf("%s N=%u collider=%d: stretch %.3g at segment %u frame %d\n", hair::solverName(method), particles, collider, worst, segment, worstFrame);
      }
}
}
