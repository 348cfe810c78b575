// Test helpers.
#include "support.h"

#include "hair/unit_vector.h"

#include "vk/check.h"
#include "vk/resources.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sys/wait.h>

namespace test {

void GpuTest::SetUp() {
  vk::resetValidationMessageCount();
  vk::ContextOptions options;
  options.validate = true;
  std::string error;
  ASSERT_TRUE(vk::createInstance(context, options, error)) << error;
  ASSERT_TRUE(vk::createDevice(context, options, VK_NULL_HANDLE, error)) << error;
}

void GpuTest::TearDown() {
  if (context.device) vkDeviceWaitIdle(context.device);
  vk::destroyContext(context);
  EXPECT_EQ(vk::validationMessageCount(), 0u) << "validation messages were reported (see the log)";
}

hair::StrandSet capSet(const hair::Scene& scene, uint32_t strands) {
  hair::StrandSettings settings = scene.strands;
  settings.count = strands;
  return hair::growSphereCap(settings, scene.head.radiusMeters, hair::simulationTransform(scene, 0.0));
}

hair::Simulation simulationFor(const vk::Context& context, const hair::Scene& scene, const hair::StrandSet& set,
                               bool diagnostics) {
  return hair::createSimulation(context, hair::makePlan(scene, set, hair::Mesh{}, 1, diagnostics), set,
                                scene.colliders);
}

void stepOnGpu(const vk::Context& context, const hair::Simulation& simulation,
               const std::vector<hair::StepInput>& steps) {
  VkCommandBuffer cmd = vk::beginOneTimeCommands(context);
  hair::recordSimulation(cmd, context, simulation, steps);
  vk::endOneTimeCommands(context, cmd);
}

namespace {
// The buffer's bytes as an array of T.
template <typename T> std::vector<T> downloadAs(const vk::Context& context, const vk::Buffer& buffer) {
  std::vector<uint8_t> bytes = vk::downloadBuffer(context, buffer);
  std::vector<T> values(bytes.size() / sizeof(T));
  std::memcpy(values.data(), bytes.data(), values.size() * sizeof(T));
  return values;
}
} // namespace

std::vector<glm::vec4> downloadVec4(const vk::Context& context, const vk::Buffer& buffer) {
  return downloadAs<glm::vec4>(context, buffer);
}

std::vector<glm::vec4> downloadTangents(const vk::Context& context, const vk::Buffer& buffer) {
  std::vector<glm::vec4> values;
  for (uint32_t p : downloadAs<uint32_t>(context, buffer))
    values.push_back(glm::vec4(hair::unpackUnitVector(p), 0.0f));
  return values;
}

std::vector<gpu::StrandStats> downloadStats(const vk::Context& context, const vk::Buffer& buffer) {
  return downloadAs<gpu::StrandStats>(context, buffer);
}

std::vector<glm::dvec3> toDouble(const std::vector<glm::vec4>& positions) {
  std::vector<glm::dvec3> result;
  for (const glm::vec4& p : positions)
    result.push_back(glm::dvec3(p));
  return result;
}

double maxStretch(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set) {
  double worst = 0.0;
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 1; i < strand.particleCount; ++i) {
      uint32_t k = strand.firstParticle + i;
      if (set.restLengths[k] <= 0.0f) continue; // a zero-length segment has no ratio
      double length = glm::length(positions[k] - positions[k - 1]);
      double stretch = std::abs(length / set.restLengths[k] - 1.0);
      worst = std::max(worst, std::isfinite(stretch) ? stretch : std::numeric_limits<double>::infinity());
    }
  return worst;
}

uint32_t strandsBentOver(const std::vector<glm::dvec3>& positions, const hair::StrandSet& set, double degrees) {
  const double cosine = std::cos(degrees * M_PI / 180.0);
  uint32_t bent = 0;
  for (const gpu::Strand& strand : set.strands) {
    bool sharp = false;
    for (uint32_t i = 2; i < strand.particleCount; ++i) {
      uint32_t k = strand.firstParticle + i;
      glm::dvec3 a = positions[k - 1] - positions[k - 2], b = positions[k] - positions[k - 1];
      double lengths = glm::length(a) * glm::length(b);
      sharp = sharp || (lengths > 0.0 && glm::dot(a, b) < cosine * lengths);
    }
    bent += sharp;
  }
  return bent;
}

void addShoulders(hair::Scene& scene) {
  for (glm::dvec3 centre : {glm::dvec3(0.0, -0.16, 0.05), glm::dvec3(0.09, -0.14, 0.0), glm::dvec3(-0.09, -0.14, 0.0)})
    scene.colliders.push_back({centre, centre.x == 0.0 ? 0.06 : 0.05});
}

void addSpherePit(hair::Scene& scene) {
  for (glm::dvec3 centre :
       {glm::dvec3(0.06, -0.15, -0.03), glm::dvec3(0.03, -0.15, -0.09), glm::dvec3(0.09, -0.15, -0.09)})
    scene.colliders.push_back({centre, 0.04});
}

static CommandResult run(const std::string& command) {
  CommandResult result;
  std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  size_t count;
  while ((count = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0)
    result.output.append(buffer, count);
  int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

CommandResult runStrands(const std::string& arguments) {
  return run(std::string("'") + STRANDS_EXECUTABLE + "' " + arguments);
}

CommandResult runStrandsUnderXvfb(const std::string& arguments) {
  if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) return {};
  return run(std::string("xvfb-run -a -s '-screen 0 1280x720x24' '") + STRANDS_EXECUTABLE + "' " + arguments);
}

} // namespace test

namespace test {

Pendulum makePendulum(double lengthMeters, double angleRadians, double frameSeconds, uint32_t substeps) {
  Pendulum pendulum;
  pendulum.scene.colliders.clear();
  pendulum.scene.motion.kind = hair::AnimationKind::None;
  pendulum.scene.solver.frameSeconds = frameSeconds;
  pendulum.scene.solver.substeps = substeps;
  glm::dvec3 tip(lengthMeters * std::sin(angleRadians), -lengthMeters * std::cos(angleRadians), 0.0);
  hair::addStrand(pendulum.set, {glm::dvec3(0.0), tip}, glm::dmat4(1.0));
  return pendulum;
}

double exactPendulumPeriod(double lengthMeters, double gravity, double angleRadians) {
  return 4.0 * std::sqrt(lengthMeters / gravity) * std::comp_ellint_1(std::sin(angleRadians / 2.0));
}

double measuredPeriod(const std::vector<double>& x, double sampleSeconds) {
  std::vector<double> crossings;
  for (size_t i = 1; i < x.size(); ++i)
    if (x[i - 1] < 0.0 && x[i] >= 0.0) crossings.push_back((i - 1 + x[i - 1] / (x[i - 1] - x[i])) * sampleSeconds);
  if (crossings.size() < 2) return 0.0;
  return (crossings.back() - crossings.front()) / double(crossings.size() - 1);
}

} // namespace test
