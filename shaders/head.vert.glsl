// A UV sphere generated from gl_VertexIndex alone (no buffers): kHeadStacks x kHeadSlices quads,
// two triangles each. The model matrix carries the head's transform and radius.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(push_constant) uniform Push { HeadDrawParams head; };
layout(location = 0) out vec3 outNormal;

const float kPi = 3.14159265358979;

void main() {
  const uint corners[6] = uint[6](0, 1, 2, 2, 1, 3);
  uint quad = gl_VertexIndex / 6;
  uint corner = corners[gl_VertexIndex % 6];
  uint stack = quad / kHeadSlices + (corner >> 1);
  uint slice = quad % kHeadSlices + (corner & 1);
  float polar = kPi * float(stack) / float(kHeadStacks);
  float azimuth = 2.0 * kPi * float(slice) / float(kHeadSlices);
  vec3 unit = vec3(sin(polar) * cos(azimuth), cos(polar), -sin(polar) * sin(azimuth));
  outNormal = normalize(mat3(head.model) * unit);
  gl_Position = head.viewProjection * (head.model * vec4(unit, 1.0));
}
