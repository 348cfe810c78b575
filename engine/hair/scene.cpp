// The default scene and the head's motion.
#include "scene.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>

namespace hair {

Scene defaultScene() { return Scene{}; }

glm::dmat4 headTransform(const Scene& scene, double timeSeconds) {
  const HeadMotion& motion = scene.motion;
  if (!motion.animate) return glm::dmat4(1.0);
  double phase = 2.0 * M_PI * motion.frequencyHz * timeSeconds;
  double yaw = motion.yawAmplitudeRadians * std::sin(phase);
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
    step.colliderCentre = glm::dvec3(step.headTransform[3]);
    step.colliderRadius = scene.head.radiusMeters + scene.head.collisionMarginMeters;
    step.damping = solver.damping;
    step.writeTangents = i + 1 == substeps;
  }
  return steps;
}

} // namespace hair
