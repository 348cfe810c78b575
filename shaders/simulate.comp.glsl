// One simulation substep for one strand per invocation, in place in the storage buffers.
//
// DFTL (Mueller et al. 2012): predict under gravity, follow the leader from root to tip with the
// collider spheres resolved inside the sweep (so lengths stay exact), then the velocity with the
// DFTL correction s_damping * (-d_{i+1}) / dt. PBD (Gauss-Seidel or Jacobi) and XPBD: predict, then
// `kIterations` passes over the distance constraints (and the bending constraints to the particle
// two ahead), the spheres as inequality constraints, and the velocity from the realized motion.
// Every solver ends with the same guards and outputs: a strand with a non-finite particle, or whose
// root jumped more than the teleport distance, is put back to its rest pose on the head (and
// counted); tangents on a frame's last substep; realized-velocity diagnostics when asked.
//
// The CPU reference (engine/hair/reference.cpp) is the same algorithm in double precision. Built
// twice: simulate.comp without collisions, simulate_colliders.comp with -DCOLLIDERS (a
// specialization constant then sets the sphere count). Validation checks descriptors against the
// unspecialized module, so a scene without colliders needs a module without the collider buffer;
// the buffers only some solvers use (previous positions, scratch, stats) are declared in every
// module and bound to a stand-in when the plan has no such buffer: specialization removes the code.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x_id = 0) in; // kSpecLocalSize
layout(constant_id = 3) const uint kSolver = kSolverDftl;
layout(constant_id = 4) const uint kIterations = 1;
layout(constant_id = 5) const bool kBending = false;
layout(constant_id = 6) const bool kStats = false;

layout(std430, binding = kBindingPositions) buffer Positions { vec4 positions[]; };
layout(std430, binding = kBindingVelocities) buffer Velocities { vec4 velocities[]; };
layout(std430, binding = kBindingTangents) writeonly buffer Tangents { vec4 tangents[]; };
layout(std430, binding = kBindingStrands) readonly buffer Strands { Strand strands[]; };
layout(std430, binding = kBindingRestLengths) readonly buffer RestLengths { float restLengths[]; };
layout(std430, binding = kBindingRestPose) readonly buffer RestPose { vec4 restPose[]; };
layout(std430, binding = kBindingPrevious) buffer Previous { vec4 previous[]; };
layout(std430, binding = kBindingScratch) buffer Scratch { vec4 scratch[]; };
layout(std430, binding = kBindingStats) writeonly buffer Stats { StrandStats stats[]; };
#ifdef COLLIDERS // the simulate_colliders.comp variant; without it there is no collision code or buffer
layout(constant_id = 1) const uint kColliderCount = 1; // kSpecColliderCount
layout(std430, binding = kBindingColliders) readonly buffer Colliders { vec4 colliders[]; };
#endif

layout(push_constant) uniform Push { StepParams step; };

#include "safe_math.glsl"

const bool kPbd = kSolver != kSolverDftl;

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
  // a is deeper inside than one segment (a root under a collider that is larger than the head, a
  // strand started inside): step outward from a by the rest length, so the length stays exact and
  // the strand leaves the sphere over the next particles.
  if (distance < radius) return a + len * safeNormalize(a - centre, safeNormalize(fromCentre, vec3(0.0, 1.0, 0.0)));
  return centre + safeNormalize(fromCentre, vec3(0.0, 1.0, 0.0)) * radius;
}

// Swept guard: if a long motion from `from` to `to` enters a sphere (a fast particle would tunnel,
// or end past the centre where the nearest surface is the far side), stop it where it enters.
// Short motions are left to the projection, so particles resting on a sphere still slide.
vec3 sweptSphere(vec3 from, vec3 to, vec3 centre, float radius) {
  vec3 motion = to - from;
  float a = dot(motion, motion);
  vec3 offset = from - centre;
  float b = dot(offset, motion);
  float c = dot(offset, offset) - radius * radius;
  if (step.guards.z == 0.0) return to;
  // Short moves cannot tunnel (the projection catches them); this also keeps sliding particles free.
  if (a < 0.0625 * radius * radius || b >= 0.0) return to; // short, or moving away
  if (c <= 0.0) return from; // on or in the sphere already, moving further in: hold
  float discriminant = b * b - a * c;
  if (discriminant <= 0.0) return to;
  float entry = (-b - sqrt(discriminant)) / a;
  return entry < 1.0 ? from + motion * entry : to;
}

// Pushes p out of every sphere (the PBD solvers' inequality constraints).
vec3 pushOutOfSpheres(vec3 p) {
#ifdef COLLIDERS
  for (uint c = 0; c < kColliderCount; ++c) {
    vec3 centre = (step.headTransform * vec4(colliders[c].xyz, 1.0)).xyz;
    vec3 fromCentre = p - centre;
    float radius = colliders[c].w;
    if (dot(fromCentre, fromCentre) < radius * radius)
      p = centre + safeNormalize(fromCentre, vec3(0.0, 1.0, 0.0)) * radius;
  }
#endif
  return p;
}

vec3 rootPosition(uint strandIndex) {
  return (step.headTransform * vec4(strands[strandIndex].rootLocal.xyz, 1.0)).xyz;
}

#include "simulate_dftl.glsl"
#include "simulate_pbd.glsl"
#include "simulate_guards.glsl"

void main() {
  uint strandIndex = gl_GlobalInvocationID.x;
  if (strandIndex >= step.strandCount) return;
  uint first = strands[strandIndex].firstParticle;
  uint count = strands[strandIndex].particleCount;
  float dt = step.gravityDt.w;
  if (count == 0 || !(dt > 0.0)) return; // dt is validated on input; never divide by a bad one

  vec3 root = rootPosition(strandIndex);
  vec3 rootOld = positions[first].xyz;
  bool teleported = distance(root, rootOld) > step.guards.x;
  vec2 motion = vec2(0.0); // realized kinetic energy and max speed
  if (teleported) resetToRestPose(first, count);
  else if (kPbd) motion = pbdStep(strandIndex, first, count, root, rootOld);
  else motion = dftlStep(strandIndex, first, count, root, rootOld);
  bool nonFinite = step.guards.y != 0.0 && !strandIsFinite(first, count);
  if (nonFinite) {
    resetToRestPose(first, count);
    motion = vec2(0.0);
  }

  vec3 rootDirection = safeNormalize(mat3(step.headTransform) * strands[strandIndex].directionLocal.xyz, vec3(0, -1, 0));
  if ((step.flags & kStepWriteTangents) != 0) writeTangents(first, count, rootDirection);
  if (kStats && (step.flags & kStepWriteStats) != 0) writeStats(strandIndex, first, count, motion, nonFinite, teleported);
}
