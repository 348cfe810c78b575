// Expands one strand segment into a camera-facing quad (strand_quad.glsl). The tangent is the
// particle's own (central difference), shared by the two segments that meet there, so bends leave
// no wedge gaps. strands_quad.vert.glsl draws the same quads without a geometry shader.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

layout(location = 0) in vec3 inTangent[];
layout(location = 1) in vec2 inStrandCoord[];

#include "strand_quad_outputs.glsl" // the outputs, the draw constants and the quad corner

void main() {
  if (hiddenByHead(headOccluder, gl_in[0].gl_Position.xyz, gl_in[1].gl_Position.xyz)) return; // nothing emitted
  vec3 segment = gl_in[1].gl_Position.xyz - gl_in[0].gl_Position.xyz;
  vec3 segmentDirection = safeNormalize(segment, vec3(0.0, -1.0, 0.0));
  for (int end = 0; end < 2; ++end) {
    for (int across = 0; across < 2; ++across) {
      QuadCorner corner = quadCorner(gl_in[end].gl_Position.xyz, inTangent[end], segmentDirection,
                                     inStrandCoord[end].y, across);
      gl_Position = corner.clip;
      outTangent = corner.tangent;
      outNormal = corner.normal;
      outWorld = corner.world;
      outStrandCoord = inStrandCoord[end];
      EmitVertex();
    }
  }
  EndPrimitive();
}
