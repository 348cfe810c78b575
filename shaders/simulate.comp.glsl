// One frame of the simulation for one strand per invocation, every substep in one dispatch (or its
// substeps in a few dispatches in turn, on a device that caps an invocation's loop passes:
// recordSimulation in engine/hair/simulation.cpp, with the loop probe, loop_probe.glsl, last). DFTL pipelines the substeps through a single
// sweep of the strand (simulate_dftl_pipelined.glsl): the strand is read once through texel views
// of the storage buffers and written once, and its state between substeps stays in variables.
// PBD and XPBD iterate over the whole strand, so they read it into this invocation's arrays, run
// the substeps one at a time on them, and write it back.
// On lavapipe each storage-buffer or indexed-array access is a loop over the SIMD lanes, and on a
// GPU it is memory traffic, so touching the strand once per frame instead of once per substep is
// most of the speed.
//
// DFTL (Mueller et al. 2012): predict under gravity, follow the leader from root to tip with the
// collider spheres resolved inside the sweep (so lengths stay exact), then the velocity with the
// DFTL correction s_damping * (-d_{i+1}) / dt. PBD (Gauss-Seidel or Jacobi) and XPBD: predict, then
// `kIterations` passes over the distance constraints (and the bending constraints to the particle
// two ahead), the spheres as inequality constraints, and the velocity from the realized motion.
// Every solver ends each substep with the same guards: a strand with a non-finite particle, or whose
// root jumped more than the teleport distance, is put back to its rest pose on the head (and
// counted). After the last substep: tangents, and realized-velocity diagnostics when asked.
//
// The CPU reference (engine/hair/reference.cpp) is the same algorithm in double precision. Built
// twice: simulate.comp without collisions, simulate_colliders.comp with -DCOLLIDERS (a
// specialization constant then sets the sphere count). Validation checks descriptors against the
// unspecialized module, so a scene without colliders needs a module without the collider buffer;
// the buffers only some passes use (stats) are declared in every module and bound to a
// stand-in when the plan has no such buffer: specialization removes the code.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x_id = 0) in; // kSpecLocalSize
layout(constant_id = 3) const uint kSolver = kSolverDftl;
layout(constant_id = 4) const uint kIterations = 1;
layout(constant_id = 5) const bool kBending = false;
layout(constant_id = 6) const bool kStats = false;
layout(constant_id = 7) const uint kMaxParticles = 16; // kSpecMaxParticles: the longest strand's count
layout(constant_id = 9) const uint kStages = 4;       // kSpecStages, DFTL: substeps per sweep, 1 to kMaxStages
layout(constant_id = 10) const bool kChunked = false; // kSpecChunked, DFTL: a frame may have more substeps than kStages
layout(constant_id = 13) const bool kPinned = false;  // kSpecPinned: some strand pins more than its root (Strand)

layout(std430, binding = kBindingPositions) writeonly buffer Positions { vec4 positions[]; };    // read via positionsIn
layout(std430, binding = kBindingVelocities) writeonly buffer Velocities { vec4 velocities[]; }; // read via velocitiesIn
layout(std430, binding = kBindingTangents) writeonly buffer Tangents { uint tangents[]; }; // packUnitVector
layout(std430, binding = kBindingStats) buffer Stats { StrandStats stats[]; }; // read: a frame's later dispatches
layout(binding = kBindingPositionsIn) uniform samplerBuffer positionsIn;   // the positions, for reading
layout(binding = kBindingVelocitiesIn) uniform samplerBuffer velocitiesIn; // the velocities, for reading
layout(binding = kBindingRestLengths) uniform samplerBuffer restLengths;
layout(binding = kBindingRestPose) uniform samplerBuffer restPoses; // head space
// Every buffer the shader only reads is read as texels: llvmpipe loads a storage buffer a lane at a
// time, a loop over the 8 lanes for each 32-bit component (the head transforms' mat4 was 128 such
// loads a SIMD group, the same in every lane), where a texel fetch is a gather a channel for all 8.
// Reading the strand records, head transforms and colliders so took 10-20% off the simulation.
layout(binding = kBindingStrands) uniform usamplerBuffer strands;              // a Strand: 3 texels (readStrand)
layout(binding = kBindingHeadTransforms) uniform samplerBuffer headTransforms; // a mat4: 4 texels, its columns
#ifdef COLLIDERS // the simulate_colliders.comp variant; without it there is no collision code or buffer
layout(constant_id = 1) const uint kColliderCount = 1; // kSpecColliderCount
layout(constant_id = 12) const uint kCreases = 0u;     // kSpecCreases: 1 two spheres overlap, 2 three (dftlCreases)
layout(binding = kBindingColliders) uniform samplerBuffer colliders; // a sphere a texel
// The spheres in simulation space (xyz centre, w radius) at each pipelined DFTL stage's substep;
// the substeps run one at a time, and the diagnostics, use row 0.
vec4 spheres[kMaxStages][kColliderCount];
#endif

layout(push_constant) uniform Push { FrameParams frame; };
#define LOOP_PROBE_BINDING kBindingLoopProbe
#include "loop_probe.glsl"

// Strand `index`'s record: its three 16-byte rows, counts first (shared.h Strand).
Strand readStrand(uint index) {
  int first = 3 * int(index);
  uvec4 counts = texelFetch(strands, first);
  return Strand(counts.x, counts.y, counts.z, counts.w, uintBitsToFloat(texelFetch(strands, first + 1)),
                uintBitsToFloat(texelFetch(strands, first + 2)));
}

// Head space to simulation space at the end of this dispatch's substep s (a frame may take several
// dispatches: recordSimulation).
mat4 substepHead(uint s) {
  int first = 4 * int(frame.firstSubstep + s);
  return mat4(texelFetch(headTransforms, first), texelFetch(headTransforms, first + 1),
              texelFetch(headTransforms, first + 2), texelFetch(headTransforms, first + 3));
}

// The strand this invocation simulates, for the whole frame. At least 64 long: Mesa turns the
// indexing of shorter arrays into select chains, which took lavapipe 15-50 s to compile per
// pipeline at 16 particles and ran no faster. The loops over it also test their end at the bottom
// of the body: llvmpipe tests a loop's end after the body, so with a test at the top only, the
// last pass would run the whole body once more with no lane active (strands_raster.comp.glsl).
const uint kArraySize = kMaxParticles > 64u ? kMaxParticles : 64u;
vec4 x[kArraySize];           // xyz position, w inverse mass (0 = pinned)
vec3 v[kArraySize];           // stored velocity
float restLength[kArraySize]; // of the segment ending at each particle
vec3 start[kArraySize];       // PBD and XPBD with more than one iteration: positions before the substep
vec4 scratch[kArraySize];     // XPBD: the multipliers over the iterations (x stretch, y bend)
float bendRest[kArraySize];   // bending on: rest distance to the particle two back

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

// The tangent at `current`: the direction from its neighbour before to its neighbour after, or
// `fallback` (the tangent before it) where the strand folds back on itself there, so that the two
// neighbours nearly meet and the direction between them would be rounding (a strand tip in the pit
// between three spheres settles on the particle two before it).
vec3 strandTangent(vec3 previous, vec3 current, vec3 next, vec3 fallback) {
  vec3 across = next - previous, after = next - current, before = current - previous;
  return dot(across, across) > 1e-4 * (dot(after, after) + dot(before, before)) ? safeNormalize(across, fallback)
                                                                               : fallback;
}

// Where a free particle at `old` with velocity `v` is after a substep under gravity alone.
vec3 predictPosition(vec3 old, vec3 v) {
  float dt = frame.gravityDt.w;
  return old + dt * v + dt * dt * frame.gravityDt.xyz;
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
  if (frame.guards.z == 0.0) return to;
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
    vec4 sphere = spheres[0][c];
    vec3 fromCentre = p - sphere.xyz;
    if (dot(fromCentre, fromCentre) < sphere.w * sphere.w)
      p = sphere.xyz + safeNormalize(fromCentre, vec3(0.0, 1.0, 0.0)) * sphere.w;
  }
#endif
  return p;
}

// Particle `particle`'s rest pose (head space), and where `head` puts it: a pinned particle's place,
// and every particle's in a reset.
vec3 restPose(uint particle) { return texelFetch(restPoses, int(particle)).xyz; }
vec3 restPoseOnHead(mat4 head, uint particle) { return (head * vec4(restPose(particle), 1.0)).xyz; }

// Where a substep's head transform `head` puts the strand's root, its growth direction there, and
// the colliders (row `row` of spheres). Every path takes them from here.
vec3 rootPosition(mat4 head, Strand strand) { return (head * vec4(strand.rootLocal.xyz, 1.0)).xyz; }
vec3 rootGrowthDirection(mat4 head, Strand strand) {
  return safeNormalize(mat3(head) * strand.directionLocal.xyz, vec3(0.0, -1.0, 0.0));
}
void placeSpheres(uint row, mat4 head) {
#ifdef COLLIDERS
  for (uint c = 0; c < kColliderCount; ++c) {
    vec4 sphere = texelFetch(colliders, int(c));
    spheres[row][c] = vec4((head * vec4(sphere.xyz, 1.0)).xyz, sphere.w);
  }
#endif
}

#include "simulate_dftl.glsl"
#include "simulate_dftl_pipelined.glsl"
#include "simulate_pbd.glsl"
#include "simulate_guards.glsl"

// Substeps `from` to the last, one at a time, on the strand in x[] and v[], each ending with the
// guards. Leaves the last one's motion, and sets a guard's flag if it reset the strand in any.
void substepsInTurn(Strand strand, uint first, uint count, uint from, inout vec2 motion, inout bool teleported,
                    inout bool nonFinite) {
  for (uint s = from; s < frame.substeps; ++s) {
    mat4 head = substepHead(s);
    placeSpheres(0, head);
    vec3 root = rootPosition(head, strand);
    vec3 rootDirection = rootGrowthDirection(head, strand);
    bool jumped = distance(root, x[0].xyz) > frame.guards.x;
    teleported = teleported || jumped;
    motion = vec2(0.0);
    bool finite = true;
    if (jumped) resetToRestPose(first, count, head);
    else if (kPbd) motion = pbdStep(head, strand, count, root, finite);
    else motion = dftlStep(head, strand, count, root, rootDirection, finite);
    bool bad = frame.guards.y != 0.0 && !finite;
    nonFinite = nonFinite || bad;
    if (bad) {
      resetToRestPose(first, count, head);
      motion = vec2(0.0);
    }
    if (s + 1u >= frame.substeps) break;
  }
}

void main() {
  uint strandIndex = gl_GlobalInvocationID.x;
  if (strandIndex >= frame.strandCount) return;
  Strand strand = readStrand(strandIndex);
  uint first = strand.firstParticle;
  uint count = min(strand.particleCount, kMaxParticles); // the plan sizes kMaxParticles to the longest
  if (count == 0 || !(frame.gravityDt.w > 0.0)) return; // dt is validated on input; never divide by a bad one

  mat4 lastHead = substepHead(frame.substeps - 1);
  vec3 rootDirection = rootGrowthDirection(lastHead, strand); // the tangents' fallback at the root
  vec2 motion = vec2(0.0); // realized kinetic energy and max speed of the last substep
  bool teleported = false, nonFinite = false;
  bool inTurn = kPbd;   // substeps one at a time: PBD always, DFTL after a reset
  uint inTurnFrom = 0;  // the first of them
  if (!kPbd) {
    bool byTeleport;
    uint reset = dftlFrame(strand, first, count, rootDirection, byTeleport, motion);
    if (reset < frame.substeps) { // rare: reset the strand after that substep, then the rest in turn
      for (uint i = 0; i < count; ++i) {
        x[i].w = texelFetch(positionsIn, int(first + i)).w; // the sweep wrote xyz only
        restLength[i] = texelFetch(restLengths, int(first + i)).x;
        if (i + 1u >= count) break;
      }
      resetToRestPose(first, count, substepHead(reset));
      teleported = byTeleport;
      nonFinite = !byTeleport;
      motion = vec2(0.0);
      inTurn = true;
      inTurnFrom = reset + 1;
    }
  } else {
    for (uint i = 0; i < count; ++i) {
      x[i] = texelFetch(positionsIn, int(first + i));
      v[i] = texelFetch(velocitiesIn, int(first + i)).xyz;
      restLength[i] = texelFetch(restLengths, int(first + i)).x;
      if (i + 1u >= count) break;
    }
    if (kBending)
      for (uint i = 2; i < count; ++i) {
        bendRest[i] = distance(restPose(first + i), restPose(first + i - 2));
        if (i + 1u >= count) break;
      }
  }
  if (inTurn) {
    substepsInTurn(strand, first, count, inTurnFrom, motion, teleported, nonFinite);
    for (uint i = 0; i < count; ++i) {
      positions[first + i].xyz = x[i].xyz;
      velocities[first + i].xyz = v[i];
      if (i + 1u >= count) break;
    }
    writeTangents(first, count, rootDirection);
  }
  if (kStats) {
    placeSpheres(0, lastHead);
    writeStats(strandIndex, first, count, motion, nonFinite, teleported);
  }
  probeLoopPasses();
}
