// The head mesh, pulled from storage buffers by index (the index buffer supplies the vertex).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(std430, binding = kBindingMeshPositions) readonly buffer Positions { vec4 positions[]; };
layout(std430, binding = kBindingMeshNormals) readonly buffer Normals { vec4 normals[]; };
layout(push_constant) uniform Push { HeadDrawParams head; };
layout(location = 0) out vec3 outNormal;

void main() {
  outNormal = normalize(mat3(head.model) * normals[gl_VertexIndex].xyz);
  gl_Position = head.viewProjection * (head.model * vec4(positions[gl_VertexIndex].xyz, 1.0));
}
