// The default scene, transforms and the head's motion.
#include "scene.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hair {
namespace {

glm::dquat rotation(const glm::dvec3& degrees) {
  glm::dvec3 radians = glm::radians(degrees);
  return glm::angleAxis(radians.z, glm::dvec3(0, 0, 1)) * glm::angleAxis(radians.y, glm::dvec3(0, 1, 0)) *
         glm::angleAxis(radians.x, glm::dvec3(1, 0, 0));
}

glm::dmat4 keyframeTransform(const HeadMotion& motion, double time) {
  const std::vector<Keyframe>& keys = motion.keyframes;
  double end = keys.back().timeSeconds;
  if (motion.loop && end > 0.0) time = std::fmod(time, end);
  size_t next = 0;
  while (next < keys.size() && keys[next].timeSeconds <= time)
    ++next;
  const Keyframe& a = keys[next == 0 ? 0 : next - 1];
  const Keyframe& b = keys[next == keys.size() ? keys.size() - 1 : next];
  double span = b.timeSeconds - a.timeSeconds;
  double t = span > 0.0 ? glm::clamp((time - a.timeSeconds) / span, 0.0, 1.0) : 0.0;
  glm::dquat spin = glm::slerp(rotation(a.rotateDegrees), rotation(b.rotateDegrees), t);
  glm::dvec3 offset = glm::mix(a.translate, b.translate, t);
  return glm::translate(glm::dmat4(1.0), offset) * glm::mat4_cast(spin);
}

} // namespace

Scene defaultScene() {
  return Scene{};
}

glm::dmat4 transformMatrix(const Transform& transform) {
  glm::dmat4 scale = glm::scale(glm::dmat4(1.0), glm::dvec3(transform.scale));
  return glm::translate(glm::dmat4(1.0), transform.translate) * glm::mat4_cast(rotation(transform.rotateDegrees)) *
         scale;
}

glm::dmat4 headTransform(const Scene& scene, double timeSeconds) {
  const HeadMotion& motion = scene.motion;
  glm::dmat4 offset = glm::translate(glm::dmat4(1.0), motion.offset);
  switch (motion.kind) {
  case AnimationKind::None: return offset;
  case AnimationKind::Keyframes: return offset * keyframeTransform(motion, timeSeconds);
  case AnimationKind::Swing: break;
  }
  double phase = 2.0 * M_PI * motion.frequencyHz * timeSeconds;
  double yaw = glm::radians(motion.yawAmplitudeDegrees) * std::sin(phase);
  double sway = motion.swayAmplitudeMeters * std::sin(phase);
  glm::dmat4 translation = glm::translate(offset, glm::dvec3(sway, 0.0, 0.0));
  return glm::rotate(translation, yaw, glm::dvec3(0.0, 1.0, 0.0));
}

glm::dvec3 simulationOrigin(const Scene& scene) { return scene.motion.offset; }

glm::dmat4 simulationTransform(const Scene& scene, double timeSeconds) {
  return glm::translate(glm::dmat4(1.0), -simulationOrigin(scene)) * headTransform(scene, timeSeconds);
}

namespace {

// The longest substep the guard allows, and how many of those a frame needs.
double longestSubstep(const Solver& solver) {
  double gravity = glm::length(solver.gravity);
  return solver.maxSubstepSeconds * (gravity > 9.81 ? std::sqrt(9.81 / gravity) : 1.0);
}

double guardSubsteps(const Solver& solver) {
  return std::ceil(solver.frameSeconds / longestSubstep(solver) - 1e-9);
}

} // namespace

uint32_t effectiveSubsteps(const Solver& solver) {
  if (!solver.guards || !(solver.frameSeconds > 0.0) || !std::isfinite(solver.frameSeconds)) return solver.substeps;
  return std::max(solver.substeps, uint32_t(std::min(guardSubsteps(solver), double(kMaxSubsteps))));
}

std::string substepGuardError(const Solver& solver) {
  if (!solver.guards || !(guardSubsteps(solver) > kMaxSubsteps)) return "";
  std::ostringstream text;
  text << "a frame of " << solver.frameSeconds << " s in substeps of at most " << longestSubstep(solver) << " s";
  if (longestSubstep(solver) != solver.maxSubstepSeconds)
    text << " (max_substep " << solver.maxSubstepSeconds << " s, shortened for gravity of "
         << glm::length(solver.gravity) << " m/s^2)";
  text << " needs " << guardSubsteps(solver) << " substeps, more than the limit of " << kMaxSubsteps;
  return text.str();
}

uint32_t dftlCreases(const std::vector<SphereCollider>& colliders) {
  auto overlap = [&](size_t a, size_t b) {
    return glm::length(colliders[a].centre - colliders[b].centre) <
           colliders[a].radiusMeters + colliders[b].radiusMeters;
  };
  uint32_t creases = 0;
  for (size_t a = 0; a < colliders.size(); ++a)
    for (size_t b = a + 1; b < colliders.size(); ++b) {
      if (!overlap(a, b)) continue;
      creases = 1;
      for (size_t c = b + 1; c < colliders.size(); ++c)
        if (overlap(a, c) && overlap(b, c)) return 2;
    }
  return creases;
}

std::vector<StepInput> frameSteps(const Scene& scene, uint64_t frameIndex, bool moveHead) {
  const Solver& solver = scene.solver;
  uint32_t substeps = effectiveSubsteps(solver);
  double dt = solver.frameSeconds / substeps;
  std::vector<StepInput> steps(substeps);
  for (uint32_t i = 0; i < substeps; ++i) {
    double time = double(frameIndex) * solver.frameSeconds + (moveHead ? double(i + 1) * dt : 0.0);
    StepInput& step = steps[i];
    step.method = solver.method;
    step.headTransform = simulationTransform(scene, time);
    step.gravity = solver.gravity;
    step.dtSeconds = dt;
    step.damping = solver.method == SolverMethod::Dftl ? solver.damping : 0.0;
    step.velocityDecay = std::exp(-solver.dampingPerSecond * dt);
    step.stretchCompliance = solver.stretchCompliance;
    step.bendCompliance = solver.bendCompliance;
    step.relaxation = solver.relaxation;
    step.teleportMeters = solver.guards ? solver.teleportMeters : 1e30;
    step.guards = solver.guards;
    step.iterations = solver.iterations;
    step.bending = solver.bending;
    step.writeTangents = i + 1 == substeps;
  }
  return steps;
}

bool isPbdFamily(SolverMethod method) {
  return method == SolverMethod::PbdGaussSeidel || method == SolverMethod::PbdJacobi || method == SolverMethod::Xpbd;
}

} // namespace hair
