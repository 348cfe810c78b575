// GPU simulation tests against the double-precision reference, on the device the loader offers
// (lavapipe in CI), with validation on.
#include "support.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace {

using namespace test;

// Frame by frame, in the default scene (swinging head, collisions, 4 substeps), for every solver:
// the CPU reference starts each frame from the GPU's state and steps it in double; the GPU's float
// result agrees to 1e-5 of the strand length (2.4 micrometres) at every particle (measured on
// lavapipe: 2.4e-7 m for DFTL), tangents to 5e-3 (measured 7.1e-5; where a strand folds back on
// itself the tangent is the one before it, as the direction between the fold's two neighbours would
// be rounding: 1.98 apart in the sphere pit's case without that). DFTL also runs with
// three more spheres under the head (addShoulders), as DFTL's collision skips the spheres a
// particle does not touch and must still resolve the others in order, and the creases where the
// neck and shoulder spheres overlap (the GPU without them is 30 mm off); and with 29 more far away
// (33 in all), past the 32 up to which Mesa unrolls the loops over spheres, where lavapipe ran the
// skipping wrong (12 mm off in frame 3) and every sphere is now taken in turn, the creases still
// resolved (without them there too: 29.5 mm off); and with three spheres that overlap each other
// (addSpherePit), where a crease can lie inside the third sphere (4.1 cm off without looking
// past it, 1000 strands). Every solver also runs with the first three particles of each strand
// pinned (strands.pinned, as a .tfx file may pin them), which ride with the swinging head, and DFTL
// with every particle pinned (no free particle for its sweep).
struct SolverCase {
  const char* name;
  hair::SolverMethod method;
  uint32_t iterations;
  bool bending;
  bool shoulders = false;
  uint32_t farSpheres = 0; // spheres that no strand reaches
  bool pit = false;        // addSpherePit: three spheres overlapping each other
  uint32_t strands = 128;  // the pit's case needs more for tips to fall into it within the 40 frames
  uint32_t pinned = 1;     // particles pinned at the start of each strand
};

const SolverCase kSolverCases[] = {
    {"dftl", hair::SolverMethod::Dftl, 1, false},
    {"dftl_four_colliders", hair::SolverMethod::Dftl, 1, false, true},
    {"dftl_33_colliders", hair::SolverMethod::Dftl, 1, false, true, 29},
    {"dftl_sphere_pit", hair::SolverMethod::Dftl, 1, false, false, 0, true, 1000},
    {"ftl", hair::SolverMethod::Ftl, 1, false},
    {"pbd_gauss_seidel", hair::SolverMethod::PbdGaussSeidel, 2, true},
    {"pbd_jacobi", hair::SolverMethod::PbdJacobi, 4, false},
    {"pbd_jacobi_bending", hair::SolverMethod::PbdJacobi, 1, true},
    {"xpbd", hair::SolverMethod::Xpbd, 3, true},
    {"dftl_pinned", hair::SolverMethod::Dftl, 1, false, true, 0, false, 128, 3},
    {"pbd_gauss_seidel_pinned", hair::SolverMethod::PbdGaussSeidel, 2, true, false, 0, false, 128, 3},
    {"pbd_jacobi_pinned", hair::SolverMethod::PbdJacobi, 4, false, false, 0, false, 128, 3},
    {"xpbd_pinned", hair::SolverMethod::Xpbd, 3, true, false, 0, false, 128, 3},
    {"dftl_pinned_whole", hair::SolverMethod::Dftl, 1, false, false, 0, false, 128, 16}};

TEST_F(GpuTest, EveryFrameMatchesTheDoublePrecisionReference) {
  for (const SolverCase& solver : kSolverCases) {
    hair::Scene scene = hair::defaultScene();
    scene.solver.method = solver.method;
    scene.solver.iterations = solver.iterations;
    scene.solver.bending = solver.bending;
    scene.solver.relaxation = solver.method == hair::SolverMethod::PbdJacobi ? 1.5 : 1.0;
    scene.solver.dampingPerSecond = 1.5; // the explicit damping is mirrored too
    if (solver.shoulders) addShoulders(scene);
    if (solver.pit) addSpherePit(scene);
    for (uint32_t i = 0; i < solver.farSpheres; ++i) scene.colliders.push_back({{10.0 + i, 10.0, 10.0}, 0.01});
    scene.strands.pinned = solver.pinned;
    hair::StrandSet set = capSet(scene, solver.strands);
    hair::Simulation simulation = simulationFor(context, scene, set);
    double worstPosition = 0.0, worstTangent = 0.0;
    for (uint64_t frame = 0; frame < 40; ++frame) {
      hair::ReferenceState reference;
      reference.positions = toDouble(downloadVec4(context, simulation.positions));
      reference.velocities = toDouble(downloadVec4(context, simulation.velocities));
      reference.tangents = toDouble(downloadTangents(context, simulation.tangents));
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
      stepOnGpu(context, simulation, steps);
      for (const hair::StepInput& step : steps) hair::referenceStep(reference, set, step, scene.colliders);
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      std::vector<glm::vec4> tangents = downloadTangents(context, simulation.tangents);
      for (size_t i = 0; i < positions.size(); ++i) {
        worstPosition = std::max(worstPosition, glm::length(glm::dvec3(positions[i]) - reference.positions[i]));
        worstTangent = std::max(worstTangent, glm::length(glm::dvec3(tangents[i]) - reference.tangents[i]));
      }
    }
    EXPECT_LT(worstPosition / scene.strands.lengthMeters, 1e-5) << solver.name << ": worst position error " << worstPosition << " m";
    EXPECT_LT(worstTangent, 5e-3) << solver.name << ": worst tangent difference " << worstTangent;
    std::printf("%s: worst per-frame error %.3g m, tangent %.3g\n", solver.name, worstPosition, worstTangent);
    hair::destroySimulation(context, simulation);
  }
}

// DFTL runs a frame's substeps pipelined through one sweep of each strand (up to 4 at a time, in
// chunks beyond). Each stage does the arithmetic of a lone substep, so a frame must equal its
// substeps dispatched one by one, bit for bit, diagnostics included (the last substep's, and the
// reset flags of any: those of the substeps one by one together): with 4
// substeps (one chunk), 8 (two of 4), 5 (3 + 2: the last chunk part-full) and 9 (three of 3: a
// middle chunk too), each also with a NaN put into one strand, which makes the first substep
// reset it and the frame run the remaining substeps one at a time; 5 and 9 also with four colliders
// (addShoulders), whose collision loop runs a different number of passes in each stage; 4 and 5
// also with the first three particles of each strand pinned, and 5 with all 16.
TEST_F(GpuTest, PipelinedSubstepsEqualTheSubstepsOneByOne) {
  struct Case {
    uint32_t substeps;
    bool shoulders;
    uint32_t pinned;
  };
  const Case cases[] = {{4u, false, 1u}, {8u, false, 1u}, {5u, false, 1u}, {9u, false, 1u}, {5u, true, 1u},
                        {9u, true, 1u},  {4u, false, 3u}, {5u, true, 3u},  {5u, false, 16u}};
  for (auto [substeps, shoulders, pinned] : cases)
    for (bool poison : {false, true}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.substeps = substeps;
      if (shoulders) addShoulders(scene);
      scene.strands.pinned = pinned;
      hair::StrandSet set = capSet(scene, 64);
      hair::Simulation whole = simulationFor(context, scene, set, true), inTurn = simulationFor(context, scene, set, true);
      uint32_t differing = 0, nonFinite = 0;
      for (uint64_t frame = 0; frame < 12; ++frame) {
        if (poison && frame == 6)
          for (hair::Simulation* simulation : {&whole, &inTurn}) {
            std::vector<glm::vec4> positions = downloadVec4(context, simulation->positions);
            positions[set.strands[5].firstParticle + 7].x = std::numeric_limits<float>::quiet_NaN();
            vk::uploadBuffer(context, simulation->positions, positions.data(), positions.size() * sizeof(glm::vec4));
          }
        std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
        ASSERT_EQ(steps.size(), substeps);
        stepOnGpu(context, whole, steps);
        std::vector<uint32_t> nonFiniteInTurn(set.strandCount(), 0u), teleportedInTurn(set.strandCount(), 0u);
        std::vector<gpu::StrandStats> statsInTurn;
        for (const hair::StepInput& step : steps) {
          stepOnGpu(context, inTurn, {step});
          statsInTurn = downloadStats(context, inTurn.stats);
          for (size_t k = 0; k < statsInTurn.size(); ++k) {
            nonFiniteInTurn[k] |= statsInTurn[k].nonFinite;
            teleportedInTurn[k] |= statsInTurn[k].teleported;
          }
        }
        for (size_t k = 0; k < statsInTurn.size(); ++k) {
          statsInTurn[k].nonFinite = nonFiniteInTurn[k];
          statsInTurn[k].teleported = teleportedInTurn[k];
        }
        std::vector<gpu::StrandStats> statsWhole = downloadStats(context, whole.stats);
        differing +=
            std::memcmp(statsWhole.data(), statsInTurn.data(), statsWhole.size() * sizeof(gpu::StrandStats)) != 0;
        for (auto buffer : {&hair::Simulation::positions, &hair::Simulation::velocities}) {
          std::vector<glm::vec4> a = downloadVec4(context, whole.*buffer), b = downloadVec4(context, inTurn.*buffer);
          for (size_t i = 0; i < a.size(); ++i) {
            differing += std::memcmp(&a[i], &b[i], sizeof(glm::vec3)) != 0;
            nonFinite += !std::isfinite(a[i].x) || !std::isfinite(a[i].y) || !std::isfinite(a[i].z);
          }
        }
        differing += vk::downloadBuffer(context, whole.tangents) != vk::downloadBuffer(context, inTurn.tangents);
      }
      hair::destroySimulation(context, whole);
      hair::destroySimulation(context, inTurn);
      EXPECT_EQ(differing, 0u) << substeps << " substeps, NaN " << poison << ", four colliders " << shoulders
                               << ", pinned " << pinned;
      EXPECT_EQ(nonFinite, 0u) << substeps << " substeps, NaN " << poison << ", four colliders " << shoulders
                               << ", pinned " << pinned;
    }
}

// A strand's pinned particles (the root and, as a .tfx file may have them, the next ones) are where
// each frame's last head transform puts their rest pose, with the head swinging, for DFTL and XPBD,
// three pinned and the whole strand: within 1e-6 m (measured on lavapipe: 1.5e-8 m, 30 frames). The first free particle
// stays at its rest length from the last pinned one under DFTL (within 1e-5; measured 5e-7). Without the pins the
// second and third particles swing away from their rest pose (measured: 47 mm DFTL, 70 mm XPBD), so the property is the
// pins'.
TEST_F(GpuTest, PinnedParticlesRideWithTheHead) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd})
    for (uint32_t pinned : {3u, 1u, 16u}) { // 16: the whole strand
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      scene.strands.pinned = pinned;
      hair::StrandSet set = capSet(scene, 64);
      hair::Simulation simulation = simulationFor(context, scene, set);
      double worstPinned = 0.0, worstLength = 0.0, awayFromRest = 0.0;
      for (uint64_t frame = 0; frame < 30; ++frame) {
        std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
        stepOnGpu(context, simulation, steps);
        std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
        glm::dmat4 head = steps.back().headTransform;
        for (const gpu::Strand& strand : set.strands) {
          for (uint32_t i = 0; i < std::max(pinned, 3u); ++i) {
            uint32_t k = strand.firstParticle + i;
            glm::dvec3 rest = glm::dvec3(head * glm::dvec4(glm::dvec3(set.restPose[k]), 1.0));
            double& worst = i < pinned ? worstPinned : awayFromRest;
            worst = std::max(worst, glm::length(glm::dvec3(positions[k]) - rest));
          }
          if (pinned >= strand.particleCount) continue; // no free particle
          uint32_t free = strand.firstParticle + pinned;
          double length = glm::length(glm::dvec3(positions[free]) - glm::dvec3(positions[free - 1]));
          worstLength = std::max(worstLength, std::abs(length / set.restLengths[free] - 1.0));
        }
      }
      hair::destroySimulation(context, simulation);
      const char* name = method == hair::SolverMethod::Dftl ? "dftl" : "xpbd";
      std::printf("%s, %u pinned: pinned particles off their rest pose by %.3g m at most, the next ones by %.3g m; "
                  "first free segment's stretch %.3g\n",
                  name, pinned, worstPinned, awayFromRest, worstLength);
      EXPECT_LT(worstPinned, 1e-6) << name << ", " << pinned << " pinned";
      if (method == hair::SolverMethod::Dftl) { // XPBD's stretch: one pass a substep (measured 0.65 here)
        EXPECT_LT(worstLength, 1e-5) << name << ", " << pinned << " pinned";
      }
      if (pinned == 1) {
        EXPECT_GT(awayFromRest, 1e-3) << name << ": the unpinned particles should swing";
      }
    }
}

// XPBD with 300 iterations x 14 substeps: one substep more than llvmpipe lets one dispatch hold.
hair::Scene xpbdPastTheLoopLimit() {
  hair::Scene scene = hair::defaultScene();
  scene.solver.method = hair::SolverMethod::Xpbd;
  scene.solver.iterations = 300;
  scene.solver.substeps = 14;
  return scene;
}

// DFTL with 64 spheres (the most a scene lists; 63 of them out of reach) and 192 particles, 8
// substeps: each particle takes every sphere in turn in every pipelined stage, and lavapipe runs
// every stage of a sweep whatever a dispatch's substeps, so the plan's 4 stages in smaller
// dispatches were cut short (the loop probe counted 1600 invocations in two frames of `strands
// bench` at 256 particles with 200 strands). And a strand reset in a sweep (a root jump) steps the
// dispatch's later substeps again one at a time, which cut dispatches of 3 (16 of 16 strands, a
// root jump at the first substep). A dispatch now holds whole sweeps of as many stages as fit
// with room for that.
hair::Scene dftlPastTheLoopLimit() {
  hair::Scene scene = hair::defaultScene();
  scene.strands.particlesPerStrand = 192;
  scene.solver.substeps = 8;
  for (uint32_t i = 1; i < 64; ++i)
    scene.colliders.push_back({{10.0 + i, 10.0, 10.0}, 0.01}); // none reached
  return scene;
}

// The same with the shoulders' three spheres in place of three far ones: they overlap the head's,
// so each particle also looks for a crease over the 64 spheres.
hair::Scene dftlWithShoulders() {
  hair::Scene scene = dftlPastTheLoopLimit();
  scene.colliders.resize(scene.colliders.size() - 3);
  addShoulders(scene);
  return scene;
}

// llvmpipe ends every loop of a shader invocation after 65535 passes in all, silently, which cut
// XPBD with 300 iterations short after 13 of 14 substeps (the strand left half-stepped: 3 mm off
// in the first frame, 0.45 m and 21 mm inside the head after 30), and the DFTL frames above too.
// The frame now goes in as many dispatches as the loop-pass count needs (12 substeps and 2 for
// XPBD, on lavapipe; four of 2 substeps with 2 stages for DFTL, also with a root jump of 1 m at each
// frame's first substep, which resets every strand; eight of 1 where the shoulders' spheres are
// among the 64, as their creases take another pass over every sphere at each particle: in four of
// 2, the root jump's frames were cut, 0.36 m off), and each frame must be the CPU reference's
// step in float, the GPU's precision, from the same state: XPBD within 1e-6 of the strand length
// (measured 0, to the bit, on lavapipe; the double step is 8e-5 m from it), DFTL within 1e-5 of
// it, the frame-by-frame tests' bound (measured 1.0e-6 m; one dispatch of 8 substeps at 128
// particles is 1.3e-6 m from it: DFTL's float rounding differs between the GPU and the CPU, and
// grows with the strand), and 2e-5 with the resets (measured 2.1e-6 m). The loop probe must count
// nothing: dispatches of 3 with 3 stages, as before the reset was counted, cut 128 invocations.
TEST_F(GpuTest, AFrameBeyondTheDevicesLoopLimitIsStillWhole) {
  struct Case {
    const char* name;
    hair::Scene scene;
    uint32_t substepsPerDispatch, stages; // on a device with llvmpipe's limit
    double tolerance;                     // of the strand length
    bool rootJump = false;                // 1 m at each frame's first substep, with the stats on
  };
  for (const Case& c : {Case{"xpbd, 300 iterations x 14 substeps", xpbdPastTheLoopLimit(), 12, 0, 1e-6},
                        Case{"dftl, 64 spheres x 192 particles x 8 substeps", dftlPastTheLoopLimit(), 2, 2, 1e-5},
                        Case{"dftl, the same with a root jump", dftlPastTheLoopLimit(), 2, 2, 2e-5, true},
                        Case{"dftl, the same with the shoulders' creases", dftlWithShoulders(), 1, 1, 1e-5},
                        Case{"dftl, the creases with a root jump", dftlWithShoulders(), 1, 1, 2e-5, true}}) {
    const hair::Scene& scene = c.scene;
    hair::StrandSet set = capSet(scene, 64);
    hair::Simulation simulation =
        simulationFor(context, scene, set, c.rootJump); // with the stats, as `bench --diagnostics`
    if (context.loopPassLimit != 0) {
      EXPECT_EQ(simulation.substepsPerDispatch, c.substepsPerDispatch) << c.name;
      EXPECT_EQ(simulation.stages, c.stages) << c.name;
    }
    double worst = 0.0;
    for (uint64_t frame = 0; frame < 2; ++frame) {
      hair::BasicReferenceState<float> reference;
      for (const glm::vec4& p : downloadVec4(context, simulation.positions))
        reference.positions.push_back(glm::vec3(p));
      for (const glm::vec4& v : downloadVec4(context, simulation.velocities))
        reference.velocities.push_back(glm::vec3(v));
      for (const glm::vec4& t : downloadTangents(context, simulation.tangents))
        reference.tangents.push_back(glm::vec3(t));
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
      if (c.rootJump && frame == 0)
        for (hair::StepInput& step : steps)
          step.headTransform = glm::translate(glm::dmat4(1.0), glm::dvec3(1.0, 0.0, 0.0)) * step.headTransform;
      stepOnGpu(context, simulation, steps);
      for (const hair::StepInput& step : steps)
        hair::referenceStep(reference, set, step, scene.colliders);
      std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
      for (size_t i = 0; i < positions.size(); ++i)
        worst = std::max(worst, double(glm::length(glm::vec3(positions[i]) - reference.positions[i])));
    }
    EXPECT_LE(worst / scene.strands.lengthMeters, c.tolerance)
        << c.name << ": worst position difference " << worst << " m";
    EXPECT_EQ(hair::loopProbeCuts(simulation.loopProbe), 0u) << c.name;
    std::printf("%s: worst difference from the float reference %.3g m\n", c.name, worst);
    hair::destroySimulation(context, simulation);
  }
}

// The loop probe (shaders/loop_probe.glsl) is what catches a frame the loop-pass count got wrong:
// XPBD with 300 iterations x 14 substeps in one dispatch, which llvmpipe cuts short after 13
// substeps, must count every strand's invocation, and the dispatches planned for it (12 + 2) none.
TEST_F(GpuTest, TheLoopProbeCountsEveryInvocationTheDeviceCutShort) {
  if (context.loopPassLimit == 0) GTEST_SKIP() << context.deviceName << " ends no loops early: it has no probe";
  for (bool planned : {true, false}) {
    hair::Scene scene = xpbdPastTheLoopLimit();
    hair::StrandSet set = capSet(scene, 64);
    hair::Simulation simulation = simulationFor(context, scene, set);
    if (!planned) simulation.substepsPerDispatch = 14;
    stepOnGpu(context, simulation, hair::frameSteps(scene, 0));
    EXPECT_EQ(hair::loopProbeCuts(simulation.loopProbe), planned ? 0u : 64u)
        << (planned ? "in the planned dispatches" : "in one dispatch");
    hair::destroySimulation(context, simulation);
  }
}

// A root jump of 1 m at the second of a frame's four substeps resets every strand, and the frame's
// stats count it: the reset flags are of any substep of the frame, also when the frame is split in
// dispatches (one a substep here). They had been the last substep's, so such a reset went
// uncounted.
TEST_F(GpuTest, AResetInsideAFrameIsCounted) {
  for (hair::SolverMethod method : {hair::SolverMethod::Dftl, hair::SolverMethod::Xpbd})
    for (uint32_t perDispatch : {4u, 1u}) {
      hair::Scene scene = hair::defaultScene();
      scene.solver.method = method;
      hair::StrandSet set = capSet(scene, 16);
      hair::Simulation simulation = simulationFor(context, scene, set, true);
      simulation.substepsPerDispatch = perDispatch;
      std::vector<hair::StepInput> steps = hair::frameSteps(scene, 0);
      ASSERT_EQ(steps.size(), 4u);
      for (size_t k = 1; k < steps.size(); ++k)
        steps[k].headTransform = glm::translate(glm::dmat4(1.0), glm::dvec3(1.0, 0.0, 0.0)) * steps[k].headTransform;
      stepOnGpu(context, simulation, steps);
      uint32_t teleported = 0, nonFinite = 0;
      for (const gpu::StrandStats& s : downloadStats(context, simulation.stats)) {
        teleported += s.teleported;
        nonFinite += s.nonFinite;
      }
      EXPECT_EQ(teleported, set.strandCount()) << int(method) << ", " << perDispatch << " substeps a dispatch";
      EXPECT_EQ(nonFinite, 0u) << int(method) << ", " << perDispatch << " substeps a dispatch";
      hair::destroySimulation(context, simulation);
    }
}

// Whole trajectories: one second of the default scene run independently in float (GPU) and double
// (CPU). Hair is chaotic (a strand balanced upright at the crown falls whichever way rounding
// tips it), so the bound is on the distribution: the median particle within 3e-5 of the strand
// length and 90% of particles within 3e-4 (measured on lavapipe: 7e-6 and 5e-5). After 0.1 s every
// particle is within 1e-4.
TEST_F(GpuTest, TrajectoriesMatchTheDoublePrecisionReference) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 256);
  hair::Simulation simulation = simulationFor(context, scene, set);
  hair::ReferenceState reference = hair::referenceInitialState(set);
  auto errors = [&] {
    std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
    std::vector<double> relative;
    for (size_t i = 0; i < positions.size(); ++i)
      relative.push_back(glm::length(glm::dvec3(positions[i]) - reference.positions[i]) / scene.strands.lengthMeters);
    std::sort(relative.begin(), relative.end());
    return relative;
  };
  for (uint64_t frame = 0; frame < 60; ++frame) {
    std::vector<hair::StepInput> steps = hair::frameSteps(scene, frame);
    stepOnGpu(context, simulation, steps);
    for (const hair::StepInput& step : steps) hair::referenceStep(reference, set, step, scene.colliders);
    if (frame + 1 == 6) {
      EXPECT_LT(errors().back(), 1e-4) << "after 0.1 s";
    }
  }
  std::vector<double> relative = errors();
  std::printf("after 1 s: median %.3g, 90th %.3g, max %.3g of the length\n", relative[relative.size() / 2], relative[relative.size() * 9 / 10], relative.back());
  EXPECT_LT(relative[relative.size() / 2], 3e-5) << "median after 1 s";
  EXPECT_LT(relative[relative.size() * 9 / 10], 3e-4) << "90th percentile after 1 s";
  hair::destroySimulation(context, simulation);
}

// Every step (one substep per frame, so each step is read back), every segment keeps its rest
// length to float precision: max |l/l0 - 1| below 1e-5, collisions with the head included.
TEST_F(GpuTest, SegmentLengthsArePreservedEveryStep) {
  hair::Scene scene = hair::defaultScene();
  scene.solver.frameSeconds = 1.0 / 240.0;
  scene.solver.substeps = 1;
  hair::StrandSet set = capSet(scene, 256);
  hair::Simulation simulation = simulationFor(context, scene, set);
  double worst = 0.0;
  for (uint64_t frame = 0; frame < 240; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    worst = std::max(worst, maxStretch(toDouble(downloadVec4(context, simulation.positions)), set));
  }
  std::printf("max |l/l0 - 1| over 240 steps: %.3g\n", worst);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(worst, 0.0); // float rounding is there: the check reads real data
  hair::destroySimulation(context, simulation);
}

// A one-segment strand on the GPU swings with the exact pendulum period within 0.5% (16 substeps
// of a 60 Hz frame, as the CPU test; float rounding leaves it at about 0.25%).
TEST_F(GpuTest, OneSegmentStrandSwingsWithThePendulumPeriod) {
  const double length = 0.2, angle = glm::radians(30.0);
  Pendulum pendulum = makePendulum(length, angle, 1.0 / 60.0, 16);
  hair::Simulation simulation = simulationFor(context, pendulum.scene, pendulum.set);
  std::vector<double> x;
  for (uint64_t frame = 0; frame < 360; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(pendulum.scene, frame));
    x.push_back(downloadVec4(context, simulation.positions)[1].x);
  }
  double exact = exactPendulumPeriod(length, 9.81, angle);
  double measured = measuredPeriod(x, pendulum.scene.solver.frameSeconds);
  EXPECT_NEAR(measured / exact, 1.0, 5e-3) << "measured " << measured << " s, exact " << exact << " s";
  std::printf("pendulum period: measured %.5f s, exact %.5f s\n", measured, exact);
  hair::destroySimulation(context, simulation);
}

// Roots follow the head transform exactly (they are kinematic).
TEST_F(GpuTest, RootsFollowTheHead) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 64);
  hair::Simulation simulation = simulationFor(context, scene, set);
  for (uint64_t frame = 0; frame < 30; ++frame) stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
  std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
  glm::dmat4 head = hair::headTransform(scene, 30 * scene.solver.frameSeconds);
  double worst = 0.0;
  for (const gpu::Strand& strand : set.strands) {
    glm::dvec3 expected = glm::dvec3(head * glm::dvec4(glm::dvec3(strand.rootLocal), 1.0));
    worst = std::max(worst, glm::length(glm::dvec3(positions[strand.firstParticle]) - expected));
  }
  EXPECT_LT(worst, 1e-6);
  hair::destroySimulation(context, simulation);
}

} // namespace

namespace {

using namespace test;

// On the GPU too, no free particle ends a frame inside the head's collider sphere.
TEST_F(GpuTest, NoParticleEndsInsideTheCollider) {
  hair::Scene scene = hair::defaultScene();
  hair::StrandSet set = capSet(scene, 256);
  hair::Simulation simulation = simulationFor(context, scene, set);
  double deepest = 0.0;
  for (uint64_t frame = 0; frame < 60; ++frame) {
    stepOnGpu(context, simulation, hair::frameSteps(scene, frame));
    std::vector<glm::vec4> positions = downloadVec4(context, simulation.positions);
    glm::dvec3 centre = glm::dvec3(hair::headTransform(scene, (frame + 1) * scene.solver.frameSeconds)[3]);
    for (const gpu::Strand& strand : set.strands)
      for (uint32_t i = 1; i < strand.particleCount; ++i)
        deepest = std::max(deepest, scene.colliders[0].radiusMeters - glm::length(glm::dvec3(positions[strand.firstParticle + i]) - centre));
  }
  EXPECT_LT(deepest, 1e-6) << "deepest penetration " << deepest << " m";
  hair::destroySimulation(context, simulation);
}

} // namespace
