// The stability matrix of docs/NUMERICS.md ("Stiff and extreme cases"): every case of the table
// as a GPU test with a pass criterion, on the device the loader offers (lavapipe in CI) with
// validation on (the fixture fails a test on any validation message). Each case runs its guard and,
// where the table names a failure, the same case with `solver.guards = false` to show what the
// guard prevents. Small strand counts keep the whole file fast. Every tolerance has the figure
// measured on lavapipe (llvmpipe, LLVM 15.0.6, 256 bits; Mesa 22.3.6; 2 cores) next to it; the margin
// is for other CPUs' and GPUs' float rounding. No other device was available to check them on.
#include "support.h"

#include "app.h"

#include "hair/metrics.h"
#include "hair/plan.h"
#include "hair/scene_file.h"
#include "hair/strand_files.h"
#include "vk/resources.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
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

bool isFinite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

uint64_t nonFiniteCount(const std::vector<glm::vec4>& values) {
  uint64_t count = 0;
  for (const glm::vec4& v : values) count += !isFinite(glm::dvec3(glm::vec3(v)));
  return count;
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

// Steps the first `frames` frames on the GPU and returns the deepest free particle in any collider
// after any of them.
double deepestOverFrames(const vk::Context& context, const hair::Simulation& simulation, const hair::Scene& scene,
                         uint64_t frames) {
  double deepest = 0.0;
  for (uint64_t frame = 0; frame < frames; ++frame) {
    std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
    stepOnGpu(context, simulation, steps);
    glm::dmat4 head = glm::dmat4(steps.back().headTransform);
    deepest = std::max(deepest, deepestPenetration(downloadVec4(context, simulation.positions), scene.colliders, head));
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

// Several frames in one submission, when nothing is read back in between.
void stepFrames(const vk::Context& context, const hair::Simulation& simulation, const hair::Scene& scene,
                uint64_t firstFrame, uint64_t frames) {
  VkCommandBuffer cmd = vk::beginOneTimeCommands(context);
  for (uint64_t frame = firstFrame; frame < firstFrame + frames; ++frame)
    hair::recordSimulation(cmd, context, simulation, hair::frameSteps(scene, frame));
  vk::endOneTimeCommands(context, cmd);
}

RunResult runScene(const vk::Context& context, const hair::Scene& scene, const hair::StrandSet& set, uint64_t frames) {
  RunResult result;
  hair::Simulation simulation = simulationFor(context, scene, set);
  std::vector<glm::dvec3> previous = toDouble(downloadVec4(context, simulation.positions));
  for (uint64_t frame = 0; frame < frames; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    std::vector<glm::vec4> raw = downloadVec4(context, simulation.positions);
    std::vector<glm::dvec3> positions = toDouble(raw);
    result.maxStretch = std::max(result.maxStretch, maxStretch(positions, set));
    result.nonFinite += nonFiniteCount(raw) + nonFiniteCount(downloadVec4(context, simulation.velocities)) +
                        nonFiniteCount(downloadTangents(context, simulation.tangents));
    result.maxSpeed = std::max(result.maxSpeed, hair::maxRealizedSpeed(previous, positions, scene.solver.frameSeconds));
    previous = positions;
  }
  result.final = previous;
  result.finalTangents = downloadTangents(context, simulation.tangents);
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
// (1/120 s: 12 of them). Without the guard the frame is one step of 0.1 s (solver.substeps = 1,
// the literal case of the table). Two seconds of the default scene, 32 strands.
TEST_F(Stability, LargeFrameStepTakesMoreSubstepsAndStaysBounded) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.frameSeconds = 0.1;
    scene.solver.substeps = 1;
    hair::StrandSet set = capSet(scene, 32);
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 12u);
    RunResult guarded = runScene(context, scene, set, 20);
    scene.solver.guards = false;
    EXPECT_EQ(hair::effectiveSubsteps(scene.solver), 1u);
    RunResult unguarded = runScene(context, scene, set, 20);
    double farGuarded = farthestFromRoot(guarded.final, set), farUnguarded = farthestFromRoot(unguarded.final, set);
    std::printf("%s, 1/10 s frame: guarded (12 substeps) stretch %.3g, farthest particle from its root %.3f L; "
                "unguarded (1 step) stretch %.3g, farthest %.3f L\n",
                name(method), guarded.maxStretch, farGuarded, unguarded.maxStretch, farUnguarded);
    EXPECT_EQ(guarded.nonFinite, 0u) << name(method);
    if (method == hair::SolverMethod::Dftl) {
      EXPECT_LT(guarded.maxStretch, 1e-5); // measured 1.1e-6 (unguarded 1.0e-6: DFTL's lengths need no guard)
      EXPECT_LT(farGuarded, 1.0 + 1e-5);   // measured 0.9998
    } else { // XPBD with one iteration and compliance 0 is PBD exactly (NUMERICS.md): the same figures
      EXPECT_LT(guarded.maxStretch, 3.0) << name(method); // measured 2.04 (0.72 at the default 60 Hz frame)
      EXPECT_LT(farGuarded, 2.0) << name(method);          // measured 1.51
      // The guard removes most of the stretch: measured 116 unguarded, 57 times the guarded figure;
      // the unguarded strands end up 64.5 strand lengths from their roots.
      EXPECT_GE(unguarded.maxStretch, 10.0 * guarded.maxStretch) << name(method);
      EXPECT_GT(farUnguarded, 10.0) << name(method);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Many short segments: 128 and 256 particles per strand, every solver, one second of the default
// scene, 16 strands. Everything stays finite. PBD's stretch grows with N (one iteration, 4
// substeps: the table's "~N^2"); the figures are bounded here to catch a regression, not because
// they are good. DFTL and FTL keep lengths to float precision without the collider (segments of
// 1.9 and 0.94 mm on positions near 0.3 m: one float ulp there is 3e-8 m, 1.6e-5 and 3.2e-5 of a
// segment); with the head's collider they do not: see the next test.
TEST_F(Stability, ManyShortSegmentsStayFinite) {
  for (uint32_t particles : {128u, 256u})
    for (hair::SolverMethod method : kAllSolvers) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.strands.particlesPerStrand = particles;
      hair::StrandSet set = capSet(scene, 16);
      RunResult run = runScene(context, scene, set, 60);
      scene.colliders.clear();
      RunResult free = runScene(context, scene, set, 60);
      std::printf("%u particles, %s: max stretch %.3g (without the collider %.3g), fastest %.3g m/s\n", particles,
                  name(method), run.maxStretch, free.maxStretch, run.maxSpeed);
      EXPECT_EQ(run.nonFinite + free.nonFinite, 0u) << particles << " " << name(method);
      if (!hair::isPbdFamily(method)) {
        EXPECT_LT(free.maxStretch, 1e-4) << particles << " " << name(method); // measured 8.4e-6 (128), 1.7e-5 (256)
        EXPECT_LT(run.maxStretch, 2.0) << particles << " " << name(method);   // measured 0.23 .. 1.34 (next test)
      } else {
        // measured 128: PBD GS and XPBD 29.9, Jacobi 46.4; 256: 61.5 and 90.1
        EXPECT_LT(run.maxStretch, particles == 128 ? 70.0 : 135.0) << particles << " " << name(method);
      }
    }
}

// DFTL promises exact lengths. The default collider (0.102 m) is 2 mm larger than the head the
// roots sit on (0.1 m), and a segment shorter than that (from about 122 particles on a 0.24 m
// strand) cannot reach the collider's surface from the root. collideSphere used to fall back to a
// radial push there, and segment 1 stretched: measured (60 frames, 16 strands) 0.46 at 128
// particles and 1.34 at 256 (FTL 0.23 and 1.14). The guard, in collideSphere, steps outward from
// a leader that is deeper than one segment by exactly the rest length; the stretch is gone.
TEST_F(Stability, ManyShortSegmentsKeepDftlLengthsWithTheHeadCollider) {
  for (uint32_t particles : {128u, 256u})
    for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Ftl}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.strands.particlesPerStrand = particles;
      hair::StrandSet set = capSet(scene, 16);
      RunResult run = runScene(context, scene, set, 60);
      std::printf("%u particles, %s, head collider: max stretch %.3g\n", particles, name(method), run.maxStretch);
      EXPECT_LT(run.maxStretch, 1e-4) << particles << " " << name(method);
    }
}

// Hair resting on the head and on three spheres under it (addShoulders), the default scene's 6000
// strands for 150 frames of its swinging head: DFTL folds no strand sharply, and leaves no
// particle inside a sphere.
// - DFTL's correction d_i is the follow-the-leader move alone; with a sphere's push counted in it
//   too, the leader of a particle on a sphere was sent into the sphere at the next substep, and
//   strands jittered into folds that stayed (measured with the double reference, strands bent
//   over 90 / 60 degrees: 59 / 128 at frame 150, 39 / 104 at frame 300; now 0 / 0 at both).
// - The neck and shoulder spheres overlap. A particle pushed out of a shoulder could stay inside
//   the neck (5.1 mm deep at frames 16 to 22, as the hair first lands there, measured on
//   lavapipe); it now goes to where both surfaces meet, and the deepest over the first 40
//   frames, checked at each, is under 1 micrometre (0.29 measured).
TEST_F(Stability, DftlFoldsNoStrandOnTheHeadAndShouldersAndLeavesNoneInside) {
  hair::Scene scene = hair::defaultScene();
  addShoulders(scene);
  hair::StrandSet set = capSet(scene, scene.strands.count);
  hair::Simulation simulation = simulationFor(context, scene, set);
  double deepest = deepestOverFrames(context, simulation, scene, 40);
  stepFrames(context, simulation, scene, 40, 110);
  std::vector<glm::dvec3> positions = toDouble(downloadVec4(context, simulation.positions));
  hair::destroySimulation(context, simulation);
  uint32_t over90 = strandsBentOver(positions, set, 90.0), over60 = strandsBentOver(positions, set, 60.0);
  std::printf("head and shoulders, 150 frames: %u of %u strands bent over 90 degrees, %u over 60; deepest in a "
              "sphere over the first 40 frames %.3g m\n",
              over90, set.strandCount(), over60, deepest);
  EXPECT_EQ(over90, 0u);
  EXPECT_LE(over60, 2u);
  EXPECT_LT(deepest, 1e-6);
}

// Where three spheres overlap each other, the point where two of them meet at a segment's length
// can lie inside the third: strand tips that fell into the pit between them stayed up to 7.4 mm
// inside it (2000 strands, 60 frames), before DFTL looked for the nearest such point inside no
// sphere (leaveCrease in simulate_dftl.glsl).
TEST_F(Stability, DftlLeavesNoParticleInThePitBetweenThreeSpheres) {
  hair::Scene scene = hair::defaultScene();
  addSpherePit(scene);
  hair::StrandSet set = capSet(scene, 2000);
  hair::Simulation simulation = simulationFor(context, scene, set);
  double deepest = deepestOverFrames(context, simulation, scene, 60);
  hair::destroySimulation(context, simulation);
  std::printf("three overlapping spheres, 60 frames: deepest in a sphere %.3g m\n", deepest);
  EXPECT_LT(deepest, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// 3. 10 g: the substeps scale with sqrt(g), 7 instead of 4 at a 60 Hz frame. DFTL exact; PBD and
// XPBD stretch bounded and below the unguarded run with 4 substeps. One second, 32 strands.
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
      EXPECT_LT(guarded.maxStretch, 1e-5); // measured 1.1e-6
    } else {
      EXPECT_LT(guarded.maxStretch, 2.5) << name(method); // measured 1.83
      EXPECT_LT(guarded.maxStretch, 0.5 * unguarded.maxStretch) << name(method); // unguarded measured 5.69
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Root teleport: the head jumps 1 m in one substep (keyframes 0.1 ms apart, at 0.502 s).
// Stepping substep by substep: with the guard the strands are at their rest pose on the head's new
// pose right after the jump, and the motion afterwards is the fall from rest again, no faster than
// the first fall at t = 0. Without it the strands are flung at tens of m/s (the jump substep itself,
// 240 m/s for everything, is left out of both).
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
          double speed = hair::maxRealizedSpeed(previous, positions, step.dtSeconds);
          if (!jumped && step.headTransform[3].x > 0.5) {
            jumped = true;
            restError = 0.0;
            for (size_t k = 0; k < positions.size(); ++k) {
              glm::dvec3 rest = glm::dvec3(step.headTransform * glm::dvec4(glm::dvec3(glm::vec3(set.restPose[k])), 1.0));
              restError = std::max(restError, isFinite(positions[k]) ? glm::length(positions[k] - rest) : 1e30);
            }
          } else if (jumped) {
            speedAfter = std::max(speedAfter, speed);
          } else {
            speedBefore = std::max(speedBefore, speed);
          }
          previous = positions;
        }
      hair::destroySimulation(context, simulation);
      std::printf("%s, 1 m teleport, guards %s: fastest before %.3g m/s, after %.3g m/s; off the rest pose right after "
                  "the jump by %.3g m\n",
                  name(method), guards ? "on" : "off", speedBefore, speedAfter, restError);
      ASSERT_TRUE(jumped);
      if (guards) {
        EXPECT_LT(restError, 1e-6) << name(method);                // measured 6.0e-8 (float rounding at x = 1 m)
        EXPECT_LT(speedAfter, 1.01 * speedBefore) << name(method); // measured equal (DFTL 5.29, PBD and XPBD 4.26 m/s)
      } else {
        EXPECT_GT(speedAfter, 20.0) << name(method); // measured DFTL 36.6, PBD and XPBD 63.3 m/s
      }
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Fast head shake: a yaw of 30 degrees at 6.08 and 12.16 Hz, peaking at 20 and 40 rad/s (no
// sway), for one second, 32 strands. frameSteps evaluates the head at every substep (the root is
// interpolated over them). DFTL keeps lengths exact; XPBD's stretch is bounded and falls with
// substeps (16 against 4); PBD at 4 substeps for comparison.
TEST_F(Stability, FastHeadShakeStaysBounded) {
  for (double omega : {20.0, 40.0}) {
    hair::Scene scene = hair::defaultScene();
    scene.motion.swayAmplitudeMeters = 0.0;
    scene.motion.frequencyHz = omega / (2.0 * M_PI * glm::radians(scene.motion.yawAmplitudeDegrees));
    hair::StrandSet set = capSet(scene, 32);
    RunResult dftl = runScene(context, scene, set, 60);
    scene.solver.method = hair::SolverMethod::Xpbd;
    RunResult xpbd4 = runScene(context, scene, set, 60);
    scene.solver.substeps = 16;
    RunResult xpbd16 = runScene(context, scene, set, 60);
    scene.solver.method = hair::SolverMethod::PbdGaussSeidel;
    scene.solver.substeps = 4;
    RunResult pbd = runScene(context, scene, set, 60);
    std::printf("shake %.0f rad/s (%.2f Hz): stretch DFTL %.3g, XPBD x4 %.3g, XPBD x16 %.3g, PBD x4 %.3g\n", omega,
                scene.motion.frequencyHz, dftl.maxStretch, xpbd4.maxStretch, xpbd16.maxStretch, pbd.maxStretch);
    EXPECT_EQ(dftl.nonFinite + xpbd4.nonFinite + xpbd16.nonFinite + pbd.nonFinite, 0u);
    EXPECT_LT(dftl.maxStretch, 1e-5) << omega;                      // measured 9.5e-7 (20), 1.0e-6 (40)
    EXPECT_LT(xpbd16.maxStretch, omega == 20.0 ? 0.2 : 0.4) << omega; // measured 0.12 (20), 0.24 (40)
    EXPECT_LT(xpbd16.maxStretch, 0.5 * xpbd4.maxStretch) << omega;   // XPBD x4 measured 0.80 (20), 0.98 (40)
  }
}

// ---------------------------------------------------------------------------------------------
// 6. A particle at 30 m/s into a sphere. One-segment strands (0.24 m pendulums, root pinned, the
// head still, FTL as there is nothing below the tip to correct) whose tips are given 30 m/s about
// the root, 0.125 m (29.8 degrees) per 1/240 s substep, toward a small sphere (radius 3 cm, 14.3
// degrees wide, about a quarter of a step) centred on the tip's circle, one sphere per strand. The
// tip is held on that circle, so a tip that gets past the sphere's centre angle has gone through
// it. Strands and spheres are 0.5 m apart in z, so each tip meets only its own sphere.
struct Shot {
  std::vector<double> sphereDegrees;  // centre angle below +x, clockwise
  std::vector<double> tipDegrees;     // the farthest each tip got
  double deepest = -1.0;              // deepest tip at the end of any substep (m, > 0 inside)
  uint32_t through() const {
    uint32_t count = 0;
    for (size_t s = 0; s < tipDegrees.size(); ++s) count += tipDegrees[s] > sphereDegrees[s];
    return count;
  }
};

Shot shootIntoSpheres(const vk::Context& context, hair::SolverMethod method, bool guards,
                      const std::vector<double>& sphereDegrees, uint32_t substeps) {
  const double length = 0.24, speed = 30.0, radius = 0.03;
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.solver.method = method;
  scene.solver.guards = guards;
  scene.colliders.clear();
  hair::StrandSet set;
  Shot shot;
  shot.sphereDegrees = sphereDegrees;
  for (size_t s = 0; s < sphereDegrees.size(); ++s) {
    glm::dvec3 root(0.0, 0.0, 0.5 * s);
    hair::addStrand(set, {root, root + glm::dvec3(length, 0.0, 0.0)}, glm::dmat4(1.0));
    double angle = glm::radians(sphereDegrees[s]);
    scene.colliders.push_back({root + length * glm::dvec3(std::cos(angle), -std::sin(angle), 0.0), radius});
  }
  shot.tipDegrees.assign(sphereDegrees.size(), 0.0);
  hair::Simulation simulation = simulationFor(context, scene, set);
  std::vector<glm::vec4> velocities(set.particleCount(), glm::vec4(0.0f));
  for (size_t s = 0; s < sphereDegrees.size(); ++s) velocities[2 * s + 1] = glm::vec4(0.0f, float(-speed), 0.0f, 0.0f);
  vk::uploadBuffer(context, simulation.velocities, velocities.data(), velocities.size() * sizeof(glm::vec4));
  uint32_t done = 0;
  for (uint64_t frame = 0; done < substeps; ++frame)
    for (const hair::StepInput& step : hair::frameSteps(scene, frame)) {
      if (done++ == substeps) break;
      stepOnGpu(context, simulation, {step});
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      for (size_t s = 0; s < sphereDegrees.size(); ++s) {
        glm::dvec3 tip = glm::dvec3(glm::vec3(positions[2 * s + 1])) - glm::dvec3(0.0, 0.0, 0.5 * s);
        shot.tipDegrees[s] = std::max(shot.tipDegrees[s], glm::degrees(std::atan2(-tip.y, tip.x)));
        shot.deepest = std::max(shot.deepest, radius - glm::length(tip + glm::dvec3(0.0, 0.0, 0.5 * s) - scene.colliders[s].centre));
      }
    }
  hair::destroySimulation(context, simulation);
  return shot;
}

// What the swept guard does catch: a step that would jump clean over the sphere (the sphere wholly
// inside the first substep's 27.5-degree arc, centres 9 to 18 degrees at eight phases) is stopped
// where it enters: after that substep no tip is past its sphere's centre and none is inside it;
// without the guard every tip is past the whole sphere.
TEST_F(Stability, SweptGuardStopsAStepThatWouldJumpOverASphere) {
  std::vector<double> centres;
  for (int s = 0; s < 8; ++s) centres.push_back(9.0 + 9.0 * (s + 0.5) / 8.0);
  for (hair::SolverMethod method : {hair::SolverMethod::Ftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    Shot guarded = shootIntoSpheres(context, method, true, centres, 1);
    Shot unguarded = shootIntoSpheres(context, method, false, centres, 1);
    double lowestUnguarded = *std::min_element(unguarded.tipDegrees.begin(), unguarded.tipDegrees.end());
    std::printf("%s, 30 m/s, one substep over a 3 cm sphere: guarded %u of 8 past the centre (deepest %.3g m), "
                "unguarded %u (every tip at >= %.1f degrees)\n",
                name(method), guarded.through(), guarded.deepest, unguarded.through(), lowestUnguarded);
    EXPECT_EQ(guarded.through(), 0u) << name(method);
    EXPECT_LT(guarded.deepest, 1e-5) << name(method); // measured 1.8e-8 (FTL), 4.8e-9 (PBD, XPBD)
    EXPECT_EQ(unguarded.through(), 8u) << name(method);
    EXPECT_GT(lowestUnguarded, 18.0 + 7.2) << name(method); // past the far side of the farthest sphere
  }
}

// The full case: the sphere's centre at eight phases across one substep's arc (16.8 to 42.8
// degrees), eight substeps. The swept guard used to stop only motion that started and ended
// outside the sphere; a step ending inside past the centre was pushed out of the far side by the
// projection, and a tip stopped at the entry kept its velocity into the sphere: measured, 6 of 8
// tips went through with the guard (FTL, PBD and XPBD alike), 8 of 8 without. The guard now
// stops every long motion that enters a sphere (from outside, or from its surface moving in) at
// the entry: 0 of 8 through, deepest 1.8e-8 m; without it, 8 of 8.
TEST_F(Stability, FastParticleDoesNotTunnelThroughASphere) {
  std::vector<double> centres;
  for (int s = 0; s < 8; ++s) centres.push_back(29.8 * (0.5 + (s + 0.5) / 8.0));
  for (hair::SolverMethod method : {hair::SolverMethod::Ftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd}) {
    Shot guarded = shootIntoSpheres(context, method, true, centres, 8);
    Shot unguarded = shootIntoSpheres(context, method, false, centres, 8);
    std::printf("%s, 30 m/s into a 3 cm sphere, 8 substeps: guarded %u of 8 through (deepest %.3g m), unguarded %u\n",
                name(method), guarded.through(), guarded.deepest, unguarded.through());
    for (size_t s = 0; s < centres.size(); ++s)
      std::printf("  sphere at %.1f degrees: tip reached %.1f guarded, %.1f unguarded\n", centres[s], guarded.tipDegrees[s],
                  unguarded.tipDegrees[s]);
    EXPECT_EQ(guarded.through(), 0u) << name(method);
    EXPECT_LT(guarded.deepest, 1e-5) << name(method);
    EXPECT_GE(unguarded.through(), 6u) << name(method);
  }
}

// ---------------------------------------------------------------------------------------------
// 7. Strands starting inside the collider: 16 strands grown inward from the scalp, straight
// through the head's centre (one particle of each exactly on it: normalize(x - centre) is NaN
// without the fallback) and out the far side, 0.3 m long; the head still. Every solver stays
// finite and has every free particle out within a few frames; DFTL keeps exact lengths.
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
      nonFinite += nonFiniteCount(positions) + nonFiniteCount(downloadTangents(context, simulation.tangents)) +
                   nonFiniteCount(downloadVec4(context, simulation.velocities));
      stretch = std::max(stretch, maxStretch(toDouble(positions), set));
      double depth = deepestPenetration(positions, scene.colliders, glm::dmat4(1.0));
      if (frame == 0) depthAfterFirst = depth;
      if (framesToOut < 0 && depth < 1e-5) framesToOut = int(frame) + 1;
    }
    hair::destroySimulation(context, simulation);
    std::printf("%s, starting through the collider: out after %d frame(s) (deepest after the first %.3g m), max stretch %.3g\n",
                name(method), framesToOut, depthAfterFirst, stretch);
    EXPECT_EQ(nonFinite, 0u) << name(method);
    EXPECT_GE(framesToOut, 1) << name(method);
    EXPECT_LE(framesToOut, 3) << name(method); // measured 1 for every solver
    if (method == hair::SolverMethod::Dftl) {
      EXPECT_LT(stretch, 1e-5); // measured 8.4e-7
    }
    // PBD and XPBD: the push-out fights the constraints on the way out (measured stretch 4.5, Jacobi 8.0).
  }
}

// ---------------------------------------------------------------------------------------------
// 8. Coincident particles and zero-length segments: among 16 normal strands, strands with two
// particles on the same spot mid-strand, with the last two coincident, and with every particle
// on the root, in the default scene (swinging head, collider), PBD and XPBD with bending on. Every
// solver: no NaN or infinity in positions, velocities or tangents over a second, and every tangent
// a unit vector.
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
      if (s % 4 == 1) points[8] = points[7];                              // a zero-length segment mid-strand
      if (s % 4 == 2) points.back() = points[points.size() - 2];         // at the tip
      if (s % 4 == 3) std::fill(points.begin(), points.end(), points[0]); // every particle on the root
      hair::addStrand(set, points, hair::simulationTransform(scene, 0.0));
    }
    RunResult run = runScene(context, scene, set, 60);
    double worstUnit = 0.0;
    for (const glm::vec4& t : run.finalTangents)
      worstUnit = std::max(worstUnit, std::abs(glm::length(glm::dvec3(glm::vec3(t))) - 1.0));
    std::printf("%s, coincident particles: non-finite values %llu, worst |tangent| - 1 %.3g\n", name(method),
                (unsigned long long)run.nonFinite, worstUnit);
    EXPECT_EQ(run.nonFinite, 0u) << name(method);
    EXPECT_LT(worstUnit, 1e-5) << name(method); // measured 1.5e-7
  }
}

// ---------------------------------------------------------------------------------------------
// 9. T parallel to V in the geometry shader: a strand pointing straight at the camera (tangent and
// view vector both exactly +z, so N = V - T (V.T) is exactly zero and the fallback perpendicular is
// taken), four within a degree of it, and one across the view as a control that the image is real,
// written as a .hair file and rendered offscreen through app::App with validation on (a static
// scene, so the tangents stay exact; no head). Every pixel outside the strands' projected box
// (padded by the strand width and 3 pixels) is the background colour, the box has drawn pixels,
// and (the fixture) no validation message.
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
  scene.solver.simulate = false;
  scene.motion.kind = hair::AnimationKind::None;
  scene.camera.eye = {0.0, 0.0, 1.0};
  scene.camera.target = {0.0, 0.0, 0.0};
  scene.material.rootWidthMeters = scene.material.tipWidthMeters = 0.01; // wide enough to cover pixels at 1 m
  scene.width = 320;
  scene.height = 240;
  app::App app;
  ASSERT_EQ(app::createApp(app, options, error), app::Created::Ok) << error;
  vk::Rgba8Image image = app::renderOffscreen(app, 3);
  glm::mat4 viewProjection = app::sceneView(app, scene.camera).viewProjection;
  app::destroyApp(app);

  double left = 1e30, right = -1e30, top = 1e30, bottom = -1e30;
  for (const std::vector<glm::dvec3>& points : file.strands)
    for (const glm::dvec3& p : points) {
      glm::vec4 clip = viewProjection * glm::vec4(glm::vec3(p), 1.0f);
      double x = (clip.x / clip.w * 0.5 + 0.5) * image.width, y = (clip.y / clip.w * 0.5 + 0.5) * image.height;
      left = std::min(left, x), right = std::max(right, x), top = std::min(top, y), bottom = std::max(bottom, y);
    }
  // Half the width at the nearest particle (0.66 m from the eye), in pixels, and 3 more.
  double pixelsPerMeter = image.height / (2.0 * std::tan(glm::radians(scene.camera.fovYDegrees) / 2.0) * 0.66);
  double pad = 3.0 + 0.5 * scene.material.rootWidthMeters * pixelsPerMeter;
  const uint8_t* background = &image.texels[0]; // a corner, far from every strand
  uint64_t outside = 0, inside = 0;
  for (uint32_t y = 0; y < image.height; ++y)
    for (uint32_t x = 0; x < image.width; ++x) {
      const uint8_t* texel = &image.texels[(size_t(y) * image.width + x) * 4];
      bool differs = std::memcmp(texel, background, 3) != 0;
      bool inBox = x + 0.5 >= left - pad && x + 0.5 <= right + pad && y + 0.5 >= top - pad && y + 0.5 <= bottom + pad;
      (inBox ? inside : outside) += differs;
    }
  std::printf("parallel to the view: strands' box x %.1f..%.1f, y %.1f..%.1f, padded by %.1f px; %llu pixels drawn "
              "inside it, %llu outside\n",
              left, right, top, bottom, pad, (unsigned long long)inside, (unsigned long long)outside);
  EXPECT_EQ(outside, 0u);
  EXPECT_GT(inside, 0u); // measured 197 pixels
  vk::writePng(std::string(STRANDS_TEST_OUTPUT_DIR) + "/parallel_to_view.png", image, error);
}

// ---------------------------------------------------------------------------------------------
// 10. Far from the origin: the head's rest pose 1 km and 10 km out (motion.offset). The simulation
// runs relative to the head (simulation space = world - offset), so it is the near-origin run:
// max stretch the same to 1e-5 and the final pose relative to the head within 1e-6 m (in world
// float32 at 10 km one ulp is 1 mm, 6% of a segment). One second of the default scene, 32 strands.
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
      double pose = maxDifference(run.final, origin.final); // both relative to the head's rest pose
      std::printf("%s at %.0f m: stretch %.3g (at the origin %.3g), final pose differs by %.3g m\n", name(method),
                  glm::length(offset), run.maxStretch, origin.maxStretch, pose);
      EXPECT_EQ(run.nonFinite, 0u);
      EXPECT_NEAR(run.maxStretch, origin.maxStretch, 1e-5) << glm::length(offset); // measured: equal
      EXPECT_LT(pose, 1e-6) << glm::length(offset);                                 // measured 0
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 11. A NaN injected into one particle (strand 3, particle 5; its y) after 10 frames of the default
// scene, 16 strands, diagnostics on. With the guard, the first substep puts that strand back at its
// rest pose, the diagnostics count it (StrandStats.nonFinite = 1 for that strand only) as does the
// CPU reference (resets = 1), and every other strand stays bit-identical to a run without the NaN.
// Without guards, PBD and XPBD keep the NaN (it spreads to the whole strand); DFTL happens to
// absorb it: safeNormalize's `lengthSquared > 1e-24` is false for NaN, so the poisoned particle is
// put along the fallback direction (the strand kinks there), the two NaN velocities the first
// substep leaves are gone 10 frames later, and nothing counts it. The other strands are untouched
// in every run (strands are independent).
TEST_F(Stability, InjectedNanResetsOnlyItsStrand) {
  const uint32_t poisoned = 3, particle = 5;
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::PbdGaussSeidel, hair::SolverMethod::Xpbd})
    for (bool guards : {true, false}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.solver.guards = guards;
      hair::StrandSet set = capSet(scene, 16);
      hair::Simulation simulation = simulationFor(context, scene, set, true), control = simulationFor(context, scene, set);
      stepFrames(context, simulation, scene, 0, 10);
      stepFrames(context, control, scene, 0, 10);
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
      std::vector<gpu::StrandStats> stats = downloadStats(context, simulation.stats);
      std::vector<glm::vec4> afterFirst = downloadVec4(context, simulation.positions);
      uint64_t nonFiniteAfterFirst = nonFiniteCount(afterFirst) + nonFiniteCount(downloadVec4(context, simulation.velocities));
      double restError = 0.0;
      for (uint32_t i = 0; i < strand.particleCount; ++i) {
        uint32_t k = strand.firstParticle + i;
        glm::dvec3 p = glm::dvec3(glm::vec3(afterFirst[k]));
        glm::dvec3 rest = glm::dvec3(first.headTransform * glm::dvec4(glm::dvec3(glm::vec3(set.restPose[k])), 1.0));
        restError = std::max(restError, isFinite(p) ? glm::length(p - rest) : 1e30);
      }
      uint32_t counted = 0;
      for (const gpu::StrandStats& s : stats) counted += s.nonFinite;

      // The rest of the frame and nine more; the other strands against the control run.
      std::vector<hair::StepInput> rest(steps.begin() + 1, steps.end());
      stepOnGpu(context, simulation, rest);
      stepOnGpu(context, control, rest);
      stepFrames(context, simulation, scene, 11, 9);
      stepFrames(context, control, scene, 11, 9);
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
      std::printf("%s, NaN injected, guards %s: after the first substep %llu non-finite values, the strand %.3g m off "
                  "its rest pose, counted %u (GPU) / %u (reference); 10 frames later %u non-finite particles in it, %u "
                  "particles changed elsewhere\n",
                  name(method), guards ? "on" : "off", (unsigned long long)nonFiniteAfterFirst, restError, counted,
                  reference.resets, poisonedNonFinite, neighboursChanged);
      EXPECT_EQ(neighboursChanged, 0u) << name(method);
      if (guards) {
        EXPECT_EQ(nonFiniteAfterFirst, 0u) << name(method);
        EXPECT_LT(restError, 1e-6) << name(method); // measured 2.4e-8
        EXPECT_EQ(stats[poisoned].nonFinite, 1u) << name(method);
        EXPECT_EQ(counted, 1u) << name(method);
        EXPECT_EQ(reference.resets, 1u) << name(method);
        EXPECT_EQ(poisonedNonFinite, 0u) << name(method);
      } else {
        EXPECT_EQ(counted, 0u) << name(method);
        EXPECT_EQ(reference.resets, 0u) << name(method);
        EXPECT_GT(nonFiniteAfterFirst, 0u) << name(method); // measured DFTL 2 (velocities), PBD and XPBD 24
        if (method == hair::SolverMethod::Dftl) {
          EXPECT_EQ(poisonedNonFinite, 0u); // absorbed, see above
        } else {
          EXPECT_EQ(poisonedNonFinite, strand.particleCount - 1) << name(method); // every free particle
        }
      }
    }
}

// ---------------------------------------------------------------------------------------------
// 12. Stiff shape at the limit: XPBD with stretch and bending compliance 0 and 32 iterations, the
// head still, two seconds of 16 straight strands falling onto the head under gravity. Finite, the
// stretch bounded (the head's push-out works against rigid constraints), and the realized energy
// never above its start by more than 1e-3 of the largest possible potential drop (sum of m g L).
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
    stretch = std::max(stretch, maxStretch(positions, set));
    last = hair::realizedEnergy(previous, positions, start.inverseMasses, scene.solver.gravity, scene.solver.frameSeconds);
    if (frame > 0) worstGain = std::max(worstGain, (last - initial) / scale);
    previous = positions;
  }
  hair::destroySimulation(context, simulation);
  std::printf("rigid XPBD (compliance 0, 32 iterations): max stretch %.3g; energy above the start at worst %.3g, at "
              "the end %.3g of sum m g L\n",
              stretch, worstGain, (last - initial) / scale);
  EXPECT_EQ(nonFinite, 0u);
  EXPECT_LT(stretch, 0.1);    // measured 0.060
  EXPECT_LT(worstGain, 1e-3); // measured -0.008 (energy only falls; -0.61 after 2 s)
}

// ---------------------------------------------------------------------------------------------
// 13. dt of 0, negative, NaN or below 1 us. A scene file with one is rejected with a clear error; a StepInput
// with one that reaches the shader or the CPU reference is skipped: every buffer unchanged, bit for
// bit, so no NaN. Every solver, after 5 frames of the default scene.
TEST_F(Stability, BadTimeStepsAreRejectedAndSkipped) {
  auto parseError = [](const std::string& text) {
    hair::Scene scene;
    std::string error;
    EXPECT_FALSE(hair::parseScene(text, "scene.json", ".", scene, error)) << text;
    return error;
  };
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": 0}}"),
            "scene.json: solver.dt: must be at least 1e-06 and at most 1 (got 0)");
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": -0.01}}"),
            "scene.json: solver.dt: must be at least 1e-06 and at most 1 (got -0.01)");
  // A step that float would make 0 (or denormal), which the shader would skip frame after frame.
  EXPECT_EQ(parseError("{\"solver\": {\"dt\": 1e-300}}"),
            "scene.json: solver.dt: must be at least 1e-06 and at most 1 (got 1e-300)");
  EXPECT_NE(parseError("{\"solver\": {\"dt\": NaN}}").find("not valid JSON"), std::string::npos); // JSON has no NaN
  EXPECT_EQ(parseError("{\"solver\": {\"max_substep\": 0}}"),
            "scene.json: solver.max_substep: must be greater than 0 and at most 1 (got 0)");

  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    scene.solver.iterations = 3;
    hair::StrandSet set = capSet(scene, 16);
    hair::Simulation simulation = simulationFor(context, scene, set);
    stepFrames(context, simulation, scene, 0, 5);
    std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
    std::vector<glm::vec4> velocities = downloadVec4(context, simulation.velocities);
    std::vector<glm::vec4> tangents = downloadTangents(context, simulation.tangents);
    for (double dt : {0.0, -1.0, kNaN}) {
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, 5);
      for (hair::StepInput& step : steps) step.dtSeconds = dt;
      stepOnGpu(context, simulation, steps);
      EXPECT_EQ(downloadVec4(context, simulation.positions), positions) << name(method) << " dt " << dt;
      EXPECT_EQ(downloadVec4(context, simulation.velocities), velocities) << name(method) << " dt " << dt;
      EXPECT_EQ(downloadTangents(context, simulation.tangents), tangents) << name(method) << " dt " << dt;
      hair::ReferenceState reference;
      reference.positions = toDouble(positions);
      reference.velocities = toDouble(velocities);
      reference.tangents = toDouble(tangents);
      for (const hair::StepInput& step : steps) hair::referenceStep(reference, set, step, scene.colliders);
      EXPECT_EQ(reference.positions, toDouble(positions)) << name(method) << " dt " << dt;
      EXPECT_EQ(reference.velocities, toDouble(velocities)) << name(method) << " dt " << dt;
      EXPECT_EQ(reference.tangents, toDouble(tangents)) << name(method) << " dt " << dt;
      EXPECT_EQ(reference.resets, 0u);
    }
    hair::destroySimulation(context, simulation);
  }
}

// ---------------------------------------------------------------------------------------------
// 14. Empty and one-particle strands among 16 normal ones (every solver, half a second of the
// default scene): the steps run with validation clean, nothing becomes non-finite, and the
// normal strands are bit-identical to a run of them alone.
TEST_F(Stability, EmptyAndOneParticleStrandsAreHarmless) {
  for (hair::SolverMethod method : kAllSolvers) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    hair::StrandSet cap = capSet(scene, 16), alone, mixed;
    glm::dmat4 head = hair::simulationTransform(scene, 0.0);
    std::vector<uint32_t> mixedFirst; // where each normal strand starts in `mixed`
    hair::addStrand(mixed, {}, head);
    for (uint32_t s = 0; s < cap.strandCount(); ++s) {
      const gpu::Strand& strand = cap.strands[s];
      std::vector<glm::dvec3> points;
      for (uint32_t i = 0; i < strand.particleCount; ++i) points.push_back(glm::dvec3(glm::vec3(cap.restPose[strand.firstParticle + i])));
      if (s % 3 == 0) hair::addStrand(mixed, {}, head);
      if (s % 3 == 1) hair::addStrand(mixed, {points[0]}, head);
      mixedFirst.push_back(mixed.particleCount());
      hair::addStrand(mixed, points, head);
      hair::addStrand(alone, points, head);
    }
    hair::addStrand(mixed, {glm::dvec3(0.0, 0.1, 0.0)}, head);
    hair::addStrand(mixed, {}, head);
    RunResult single = runScene(context, scene, alone, 30);
    RunResult run = runScene(context, scene, mixed, 30);
    double worst = 0.0;
    for (uint32_t s = 0; s < alone.strandCount(); ++s)
      for (uint32_t i = 0; i < alone.strands[s].particleCount; ++i)
        worst = std::max(worst, glm::length(run.final[mixedFirst[s] + i] - single.final[alone.strands[s].firstParticle + i]));
    std::printf("%s, empty and one-particle strands: non-finite values %llu, normal strands differ by %.3g m\n",
                name(method), (unsigned long long)run.nonFinite, worst);
    EXPECT_EQ(run.nonFinite, 0u) << name(method);
    EXPECT_EQ(worst, 0.0) << name(method); // measured: bit-identical
  }
}

// ---------------------------------------------------------------------------------------------
// 15. Bending stiffness follows the compliance, not the iteration or substep count (XPBD). A clamped
// horizontal cantilever: root and second particle pinned (w = 0; with the root alone pinned the
// strand pivots freely), no collider, the head still, bending on (a distance constraint to the
// particle two ahead), stretch compliance 0, dampingPerSecond 4 to settle; the settled tip sag
// after 5 s (it moves by under 1e-3 in the last second) over (iterations, substeps) in
// {(4,4), (16,4), (4,16)}, and (64,16) as the converged answer.
double settledSag(const vk::Context& context, hair::SolverMethod method, uint32_t iterations, uint32_t substeps,
                  uint32_t particles, double compliance, double* drift) {
  hair::Scene scene = hair::defaultScene();
  scene.motion.kind = hair::AnimationKind::None;
  scene.colliders.clear();
  scene.solver.method = method;
  scene.solver.iterations = iterations;
  scene.solver.substeps = substeps;
  scene.solver.bending = true;
  scene.solver.bendCompliance = compliance;
  scene.solver.stretchCompliance = 0.0;
  scene.solver.dampingPerSecond = 4.0;
  hair::StrandSet set;
  std::vector<glm::dvec3> points;
  for (uint32_t i = 0; i < particles; ++i) points.push_back(glm::dvec3(0.24 * i / (particles - 1), 0.0, 0.0));
  hair::addStrand(set, points, glm::dmat4(1.0));
  set.positions[1].w = 0.0f;
  hair::Simulation simulation = simulationFor(context, scene, set);
  stepFrames(context, simulation, scene, 0, 240);
  double earlier = -double(downloadVec4(context, simulation.positions).back().y);
  stepFrames(context, simulation, scene, 240, 60);
  double sag = -double(downloadVec4(context, simulation.positions).back().y);
  hair::destroySimulation(context, simulation);
  *drift = std::abs(sag - earlier) / sag;
  return sag;
}

struct SagGrid {
  double low = 1e30, high = 0.0, converged = 0.0;
  double spread() const { return (high - low) / low; }
};

SagGrid sagGrid(const vk::Context& context, hair::SolverMethod method, uint32_t particles, double compliance) {
  SagGrid grid;
  for (auto [iterations, substeps] : {std::pair{4u, 4u}, std::pair{16u, 4u}, std::pair{4u, 16u}, std::pair{64u, 16u}}) {
    double drift = 0.0;
    double sag = settledSag(context, method, iterations, substeps, particles, compliance, &drift);
    std::printf("  %s, %u particles, bend compliance %g, %2u iterations x %2u substeps: tip sag %.5f m (drift in the "
                "last second %.1e)\n",
                name(method), particles, compliance, iterations, substeps, sag, drift);
    EXPECT_LT(drift, 1e-3) << name(method) << " " << iterations << "x" << substeps; // settled (measured <= 1.1e-4)
    if (iterations == 64) {
      grid.converged = sag;
    } else {
      grid.low = std::min(grid.low, sag);
      grid.high = std::max(grid.high, sag);
    }
  }
  return grid;
}

// Where XPBD's compliance governs, bendCompliance 1e-5 with 8 particles (alpha / dt^2 = 0.58 at 4
// substeps, 9.2 at 16, against w = 1): the XPBD sag is the converged one at every grid point, PBD's
// moves with the iteration count. Measured: XPBD 0.18886 / 0.18559 / 0.18498 (converged 0.18480),
// spread 2.1%; PBD 0.18516 / 0.17031 / 0.17096 (its (64,16) is 0.10864), spread 8.7%.
TEST_F(Stability, XpbdBendingStiffnessIsIndependentOfIterationsAndSubsteps) {
  SagGrid xpbd = sagGrid(context, hair::SolverMethod::Xpbd, 8, 1e-5);
  SagGrid pbd = sagGrid(context, hair::SolverMethod::PbdGaussSeidel, 8, 1e-5);
  std::printf("cantilever, 8 particles, compliance 1e-5: spread XPBD %.3g (converged %.5f), PBD %.3g (at 64x16 %.5f)\n",
              xpbd.spread(), xpbd.converged, pbd.spread(), pbd.converged);
  EXPECT_LT(xpbd.spread(), 0.05);
  EXPECT_LT(std::abs(xpbd.high / xpbd.converged - 1.0), 0.05); // measured 2.2%
  EXPECT_LT(std::abs(xpbd.low / xpbd.converged - 1.0), 0.05);
  EXPECT_GT(pbd.spread(), 3.0 * xpbd.spread()); // measured 4.1x
  EXPECT_GT(pbd.high / pbd.converged - 1.0, 0.3); // PBD's stiffness grows with iterations: measured 70%
}

// ---------------------------------------------------------------------------------------------
// 16. Frame rate: 30, 60 and 120 Hz frames with the same substep length (1/240 s: 8, 4 and 2
// substeps) end in the same state after one second of the default scene's swing (32 strands). The
// substeps land on the same times, so the runs agree to float rounding.
std::vector<glm::dvec3> afterOneSecond(const vk::Context& context, hair::Scene scene, double hz, uint32_t substeps,
                                       double maxSubstep) {
  scene.solver.frameSeconds = 1.0 / hz;
  scene.solver.substeps = substeps;
  scene.solver.maxSubstepSeconds = maxSubstep;
  EXPECT_EQ(hair::effectiveSubsteps(scene.solver), uint32_t(std::lround(240.0 / hz))) << hz << " Hz";
  hair::StrandSet set = capSet(scene, 32);
  hair::Simulation simulation = simulationFor(context, scene, set);
  stepFrames(context, simulation, scene, 0, uint64_t(std::lround(hz)));
  std::vector<glm::dvec3> positions = toDouble(downloadVec4(context, simulation.positions));
  hair::destroySimulation(context, simulation);
  return positions;
}

// One second of the default scene at 30 and 120 Hz against 60 Hz, for DFTL and XPBD, with
// `substeps` per frame at 30/60/120 Hz and the substep limit `maxSubstep`: the largest particle
// difference is under 1e-6 m (measured 0: bit-identical, since the substeps land on the same times).
void expectSamePose(const vk::Context& context, const uint32_t (&substeps)[3], double maxSubstep, const char* how) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd}) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = method;
    std::vector<glm::dvec3> at60 = afterOneSecond(context, scene, 60.0, substeps[1], maxSubstep);
    double d30 = maxDifference(afterOneSecond(context, scene, 30.0, substeps[0], maxSubstep), at60);
    double d120 = maxDifference(afterOneSecond(context, scene, 120.0, substeps[2], maxSubstep), at60);
    std::printf("%s, %s, 30 and 120 Hz against 60 Hz: max particle difference %.3g and %.3g m\n", name(method), how,
                d30, d120);
    EXPECT_LT(d30, 1e-6) << name(method);
    EXPECT_LT(d120, 1e-6) << name(method);
  }
}

TEST_F(FrameRate, SamePoseAt30_60_120HzWithEqualSubsteps) {
  expectSamePose(context, {8, 4, 2}, 1.0 / 120.0, "8, 4 and 2 substeps");
}

// The same with the automatic limit choosing: substeps = 1 and maxSubstepSeconds = 1/240 give 8, 4
// and 2 substeps.
TEST_F(FrameRate, SamePoseWhenTheSubstepLimitChoosesTheSubsteps) {
  expectSamePose(context, {1, 1, 1}, 1.0 / 240.0, "maxSubstepSeconds 1/240");
}

} // namespace
