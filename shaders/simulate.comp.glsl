// One DFTL step (Mueller et al. 2012) for one strand per invocation, in place in the storage
// buffers: predict under gravity, follow the leader from root to tip with the head-sphere collision
// resolved inside the sweep (so lengths stay exact), then the velocity with the DFTL correction
// s_damping * (-d_{i+1}) / dt, and on a frame's last substep the tangents the renderer reads.
// The CPU reference (engine/hair/reference.cpp) is the same algorithm in double precision.
// Built twice: simulate.comp without collisions, simulate_colliders.comp with -DCOLLIDERS (a
// specialization constant then sets the sphere count). Validation checks descriptors against the
// unspecialized module, so a scene without colliders needs a module without the collider buffer.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x_id = 0) in; // kSpecLocalSize

layout(std430, binding = kBindingPositions) buffer Positions { vec4 positions[]; };
layout(std430, binding = kBindingVelocities) buffer Velocities { vec4 velocities[]; };
layout(std430, binding = kBindingTangents) writeonly buffer Tangents { vec4 tangents[]; };
layout(std430, binding = kBindingStrands) readonly buffer Strands { Strand strands[]; };
layout(std430, binding = kBindingRestLengths) readonly buffer RestLengths { float restLengths[]; };
#ifdef COLLIDERS // the simulate_colliders.comp variant; without it there is no collision code or buffer
layout(constant_id = 1) const uint kColliderCount = 1; // kSpecColliderCount
layout(std430, binding = kBindingColliders) readonly buffer Colliders { vec4 colliders[]; };
#endif

layout(push_constant) uniform Push { StepParams step; };

#include "safe_math.glsl"

// Moves q (a point at distance `len` from the settled particle a) out of a collider sphere while
// keeping |q - a| = len: the nearest point on the circle where both spheres meet. When no point at
// that length touches the surface (a deep inside), it falls back to a radial push.
vec3 collideSphere(vec3 a, vec3 q, float len, vec3 centre, float radius) {
  vec3 fromCentre = q - centre;
  if (dot(fromCentre, fromCentre) >= radius * radius) return q;
  vec3 toCentre = centre - a;
  float distance = length(toCentre);
  if (distance > 1e-6 * radius && len >= abs(radius - distance) && len <= radius + distance) {
    vec3 axis = toCentre / distance;
    float along = (len * len - radius * radius + distance * distance) / (2.0 * distance);
    float circleRadius = sqrt(max(len * len - along * along, 0.0));
    vec3 side = (q - a) - axis * dot(q - a, axis);
    side = safeNormalize(side, anyPerpendicular(axis));
    return a + axis * along + side * circleRadius;
  }
  return centre + safeNormalize(fromCentre, vec3(0.0, 1.0, 0.0)) * radius;
}

void writeTangents(uint first, uint count, vec3 fallback) {
  vec3 previous = positions[first].xyz;
  vec3 current = previous;
  for (uint i = 0; i < count; ++i) {
    vec3 next = positions[first + min(i + 1, count - 1)].xyz;
    vec3 tangent = safeNormalize(next - previous, fallback);
    tangents[first + i] = vec4(tangent, 0.0);
    fallback = tangent;
    previous = current;
    current = next;
  }
}

void main() {
  uint strandIndex = gl_GlobalInvocationID.x;
  if (strandIndex >= step.strandCount) return;
  uint first = strands[strandIndex].firstParticle;
  uint count = strands[strandIndex].particleCount;
  if (count == 0) return;

  float dt = step.gravityDt.w;
  vec3 gravity = step.gravityDt.xyz;
  float damping = step.damping;

  // The root is kinematic: it follows the head.
  vec3 root = (step.headTransform * vec4(strands[strandIndex].rootLocal.xyz, 1.0)).xyz;
  vec3 rootOld = positions[first].xyz;
  positions[first].xyz = root;
  velocities[first].xyz = (root - rootOld) / dt;
  vec3 direction = normalize(mat3(step.headTransform) * strands[strandIndex].directionLocal.xyz);

  vec3 leader = root;   // settled position of particle i-1
  vec3 leaderOld = root; // its position before this step
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec3 x = positions[k].xyz;
    vec3 predicted = x + dt * velocities[k].xyz + dt * dt * gravity;
    float len = restLengths[k];
    vec3 q = leader + len * safeNormalize(predicted - leader, direction);
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c) {
      vec3 centre = (step.headTransform * vec4(colliders[c].xyz, 1.0)).xyz;
      q = collideSphere(leader, q, len, centre, colliders[c].w);
    }
#endif
    vec3 correction = q - predicted; // d_i
    if (i >= 2) {
      uint j = k - 1;
      velocities[j].xyz = (leader - leaderOld) / dt - damping * correction / dt;
    }
    positions[k].xyz = q;
    direction = safeNormalize(q - leader, direction);
    leaderOld = x;
    leader = q;
  }
  if (count >= 2) velocities[first + count - 1].xyz = (leader - leaderOld) / dt; // d_{n+1} = 0

  if (step.writeTangents != 0) {
    vec3 rootDirection = normalize(mat3(step.headTransform) * strands[strandIndex].directionLocal.xyz);
    writeTangents(first, count, rootDirection);
  }
}
