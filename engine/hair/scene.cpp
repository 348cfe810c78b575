// The default scene, transforms and the head's motion.
#include "scene.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>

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
  switch (motion.kind) {
  case AnimationKind::None: return glm::dmat4(1.0);
  case AnimationKind::Keyframes: return keyframeTransform(motion, timeSeconds);
  case AnimationKind::Swing: break;
  }
  double phase = 2.0 * M_PI * motion.frequencyHz * timeSeconds;
  double yaw = glm::radians(motion.yawAmplitudeDegrees) * std::sin(phase);
  double sway = motion.swayAmplitudeMeters * std::sin(phase);
  glm::dmat4 translation = glm::translate(glm::dmat4(1.0), glm::dvec3(sway, 0.0, 0.0));
  return glm::rotate(translation, yaw, glm::dvec3(0.0, 1.0, 0.0));
}

std::vector<StepInput> frameSteps(const Scene& scene, uint64_t frameIndex, bool moveHead) {
  const Solver& solver = scene.solver;
  uint32_t substeps = solver.substeps;
  double dt = solver.frameSeconds / substeps;
  std::vector<StepInput> steps(substeps);
  for (uint32_t i = 0; i < substeps; ++i) {
    double time = double(frameIndex) * solver.frameSeconds + (moveHead ? double(i + 1) * dt : 0.0);
    StepInput& step = steps[i];
    step.headTransform = headTransform(scene, time);
    step.gravity = solver.gravity;
    step.dtSeconds = dt;
    step.damping = solver.damping;
    step.writeTangents = i + 1 == substeps;
  }
  return steps;
}

} // namespace hair
