// DFTL in double precision. Keep in step with shaders/simulate.comp.glsl: same order of operations,
// same collision projection, same fallbacks for degenerate directions.
#include "reference.h"

#include <cmath>

namespace hair {
namespace {

using glm::dvec3;

dvec3 safeNormalize(dvec3 v, dvec3 fallback) {
  double lengthSquared = glm::dot(v, v);
  return lengthSquared > 1e-24 ? v / std::sqrt(lengthSquared) : fallback;
}

dvec3 anyPerpendicular(dvec3 n) {
  dvec3 other = std::abs(n.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
  return glm::normalize(glm::cross(n, other));
}

dvec3 collideSphere(dvec3 a, dvec3 q, double len, dvec3 centre, double radius) {
  dvec3 fromCentre = q - centre;
  if (glm::dot(fromCentre, fromCentre) >= radius * radius) return q;
  dvec3 toCentre = centre - a;
  double distance = glm::length(toCentre);
  if (distance > 1e-6 * radius && len >= std::abs(radius - distance) && len <= radius + distance) {
    dvec3 axis = toCentre / distance;
    double along = (len * len - radius * radius + distance * distance) / (2.0 * distance);
    double circleRadius = std::sqrt(std::max(len * len - along * along, 0.0));
    dvec3 side = (q - a) - axis * glm::dot(q - a, axis);
    side = safeNormalize(side, anyPerpendicular(axis));
    return a + axis * along + side * circleRadius;
  }
  return centre + safeNormalize(fromCentre, dvec3(0, 1, 0)) * radius;
}

void writeTangents(ReferenceState& state, uint32_t first, uint32_t count, dvec3 fallback) {
  dvec3 previous = state.positions[first];
  dvec3 current = previous;
  for (uint32_t i = 0; i < count; ++i) {
    dvec3 next = state.positions[first + std::min(i + 1, count - 1)];
    dvec3 tangent = safeNormalize(next - previous, fallback);
    state.tangents[first + i] = tangent;
    fallback = tangent;
    previous = current;
    current = next;
  }
}

} // namespace

ReferenceState referenceInitialState(const StrandSet& set) {
  ReferenceState state;
  for (const glm::vec4& position : set.positions) state.positions.push_back(dvec3(position));
  state.velocities.assign(set.positions.size(), dvec3(0.0));
  state.tangents.assign(set.positions.size(), dvec3(0.0));
  return state;
}

void referenceStep(ReferenceState& state, const StrandSet& set, const StepInput& step,
                   const std::vector<SphereCollider>& colliders) {
  double dt = step.dtSeconds;
  glm::dmat3 rotation = glm::dmat3(step.headTransform);
  for (const gpu::Strand& strand : set.strands) {
    uint32_t first = strand.firstParticle, count = strand.particleCount;
    if (count == 0) continue;
    dvec3 root = dvec3(step.headTransform * glm::dvec4(dvec3(strand.rootLocal), 1.0));
    dvec3 rootOld = state.positions[first];
    state.positions[first] = root;
    state.velocities[first] = (root - rootOld) / dt;
    dvec3 direction = glm::normalize(rotation * dvec3(strand.directionLocal));

    dvec3 leader = root, leaderOld = root;
    for (uint32_t i = 1; i < count; ++i) {
      uint32_t k = first + i;
      dvec3 x = state.positions[k];
      dvec3 predicted = x + dt * state.velocities[k] + dt * dt * step.gravity;
      double len = set.restLengths[k];
      dvec3 q = leader + len * safeNormalize(predicted - leader, direction);
      for (const SphereCollider& collider : colliders) {
        // The same inputs the GPU gets (float), stepped in double.
        dvec3 centre = dvec3(step.headTransform * glm::dvec4(dvec3(glm::vec3(collider.centre)), 1.0));
        q = collideSphere(leader, q, len, centre, double(float(collider.radiusMeters)));
      }
      dvec3 correction = q - predicted;
      if (i >= 2) state.velocities[k - 1] = (leader - leaderOld) / dt - step.damping * correction / dt;
      state.positions[k] = q;
      direction = safeNormalize(q - leader, direction);
      leaderOld = x;
      leader = q;
    }
    if (count >= 2) state.velocities[first + count - 1] = (leader - leaderOld) / dt;
    if (step.writeTangents)
      writeTangents(state, first, count, glm::normalize(rotation * dvec3(strand.directionLocal)));
  }
}

} // namespace hair
