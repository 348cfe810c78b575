// The vertex-shader expansion: six vertices per segment, two triangles of the same quad the
// geometry shader emits (strand_quad.glsl), pulled from the simulation's buffers by index. No
// geometry stage: on some devices (lavapipe among them) this is the faster path; `strands bench
// --expansion` measures both.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(std430, binding = kBindingRenderPositions) readonly buffer Positions { vec4 positions[]; };
layout(std430, binding = kBindingRenderTangents) readonly buffer Tangents { uint tangents[]; }; // packUnitVector
layout(std430, binding = kBindingRenderAttributes) readonly buffer Attributes { ParticleAttributes attributes[]; };
layout(std430, binding = kBindingRenderSegments) readonly buffer Segments { uint segmentParticles[]; };

#include "strand_quad_outputs.glsl" // the outputs, the draw constants and the quad corner

void main() {
  const int corners[6] = int[6](0, 1, 2, 2, 1, 3); // the geometry shader's strip as two triangles
  uint segment = uint(gl_VertexIndex) / 6u;
  int corner = corners[uint(gl_VertexIndex) % 6u];
  int end = corner >> 1;
  uint first = segmentParticles[2u * segment], second = segmentParticles[2u * segment + 1u];
  uint particle = end == 0 ? first : second;
  vec3 x0 = positions[first].xyz, x1 = positions[second].xyz;
  vec3 segmentDirection = safeNormalize(x1 - x0, vec3(0.0, -1.0, 0.0));
  ParticleAttributes particleAttributes = attributes[particle];
  QuadCorner quad = quadCorner(end == 0 ? x0 : x1, unpackUnitVector(tangents[particle]), segmentDirection,
                               particleAttributes.rootDistance, corner & 1);
  gl_Position = quad.clip;
  outTangent = quad.tangent;
  outNormal = quad.normal;
  outWorld = quad.world;
  outStrandCoord = vec2((float(particleAttributes.strandIndex) + 0.5) / draw.widthCount.z, particleAttributes.rootDistance);
  // A quad the head hides: all six corners past the view's right edge, so both triangles are dropped.
  if (hiddenByHead(headOccluder, x0, x1)) gl_Position = vec4(2.0, 0.0, 0.5, 1.0);
}
