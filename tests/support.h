// Test helpers: a validated Vulkan context, GPU stepping of a simulation, and running the CLI.
#pragma once
#include "hair/reference.h"
#include "hair/simulation.h"
#include "vk/context.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace test {

// A fixture whose context has validation (with synchronization validation) on; a test fails if
// any validation warning or error was reported during it.
class GpuTest : public ::testing::Test {
protected:
  void SetUp() override;
  void TearDown() override;
  vk::Context context;
};

// `strands` strands of the scene's cap emitter, placed as loadSceneAssets places them.
hair::StrandSet capSet(const hair::Scene& scene, uint32_t strands);
// The scene's simulation of `set`, as its frame plan has it.
hair::Simulation simulationFor(const vk::Context& context, const hair::Scene& scene, const hair::StrandSet& set,
                               bool diagnostics = false);

// Records one frame's substeps on the GPU and waits.
void stepOnGpu(const vk::Context& context, const hair::Simulation& simulation,
               const std::vector<hair::StepInput>& steps);
std::vector<glm::vec4> downloadVec4(const vk::Context& context, const vk::Buffer& buffer);
// The packed tangent buffer, unpacked (w = 0).
std::vector<glm::vec4> downloadTangents(const vk::Context& context, const vk::Buffer& buffer);
// The per-strand diagnostics (the plan must have asked for them).
std::vector<gpu::StrandStats> downloadStats(const vk::Context& context, const vk::Buffer& buffer);

// Largest |segment length / rest length - 1| over every segment with a rest length (infinite
// when a segment is not finite).
double maxStretch(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set);
// The strands with a bend sharper than `degrees` anywhere: the angle between a segment's direction
// and the next one's (0 straight on, 180 folded back), over segments of non-zero length.
uint32_t strandsBentOver(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set, double degrees);

// Three spheres under the head's (neck and shoulders), where the hanging strands rest.
void addShoulders(hair::Scene& scene);
// Three spheres of 4 cm under the side of the head, each overlapping the other two, with a pit
// between them that strand tips fall into: where two of them meet there can lie inside the third.
void addSpherePit(hair::Scene& scene);

struct CommandResult {
  int status = -1;
  std::string output; // stdout and stderr together
};
// Runs the strands executable with `arguments` (a shell-quoted string).
CommandResult runStrands(const std::string& arguments);
// The same, under a virtual X server (xvfb-run), or status -1 if xvfb-run is missing.
CommandResult runStrandsUnderXvfb(const std::string& arguments);

std::vector<glm::dvec3> toDouble(const std::vector<glm::vec4>& positions);

} // namespace test

namespace test {

// A one-segment strand (a simple pendulum of length `lengthMeters`) released at rest at
// `angleRadians` from the vertical, in a scene with no collider and a still head.
struct Pendulum {
  hair::Scene scene;
  hair::StrandSet set;
};
Pendulum makePendulum(double lengthMeters, double angleRadians, double frameSeconds, uint32_t substeps);

// T = 4 sqrt(L/g) K(sin(theta0/2)), the exact period of a simple pendulum (docs/NUMERICS.md).
double exactPendulumPeriod(double lengthMeters, double gravity, double angleRadians);

// Mean period from the upward zero crossings of x(t) (linear interpolation between samples).
double measuredPeriod(const std::vector<double>& x, double sampleSeconds);

} // namespace test
