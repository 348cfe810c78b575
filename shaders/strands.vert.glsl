// Pulls one particle of the simulation's buffers by index (no vertex buffers, no copies): world
// position, tangent and the static texture coordinates. The geometry shader builds the quad.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(std430, binding = kBindingRenderPositions) readonly buffer Positions { vec4 positions[]; };
layout(std430, binding = kBindingRenderTangents) readonly buffer Tangents { uint tangents[]; }; // packUnitVector
layout(std430, binding = kBindingRenderAttributes) readonly buffer Attributes {
  ParticleAttributes attributes[];
};

layout(location = 0) out vec3 outTangent;
layout(location = 1) out vec2 outStrandCoord; // x: strand id in [0, 1), y: distance to root in [0, 1]

layout(push_constant) uniform Push { DrawParams draw; };

#include "safe_math.glsl"

void main() {
  uint particle = gl_VertexIndex;
  gl_Position = vec4(positions[particle].xyz, 1.0);
  outTangent = unpackUnitVector(tangents[particle]);
  ParticleAttributes particleAttributes = attributes[particle];
  outStrandCoord = vec2((float(particleAttributes.strandIndex) + 0.5) / draw.widthCount.z, particleAttributes.rootDistance);
}
