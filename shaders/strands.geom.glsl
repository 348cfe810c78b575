// Expands one strand segment into a camera-facing quad. At each end, Gram-Schmidt against the view
// vector gives the quad normal N = V - T (V.T) and the side B = T x N. The tangent is the particle's
// own (central difference), shared by the two segments that meet there, so bends leave no wedge
// gaps. When T is parallel to V the segment projects to a point; any perpendicular serves as N.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

layout(location = 0) in vec3 inTangent[];
layout(location = 1) in vec2 inStrandCoord[];

layout(location = 0) out vec3 outTangent;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec3 outWorld;
layout(location = 3) out vec2 outStrandCoord;

layout(push_constant) uniform Push { DrawParams draw; };

#include "safe_math.glsl"

void main() {
  vec3 segment = gl_in[1].gl_Position.xyz - gl_in[0].gl_Position.xyz;
  vec3 segmentDirection = safeNormalize(segment, vec3(0.0, -1.0, 0.0));
  for (int end = 0; end < 2; ++end) {
    vec3 x = gl_in[end].gl_Position.xyz;
    vec3 tangent = safeNormalize(inTangent[end], segmentDirection);
    vec3 view = safeNormalize(draw.eye.xyz - x, vec3(0.0, 0.0, 1.0));
    vec3 normal = safeNormalize(view - tangent * dot(view, tangent), anyPerpendicular(tangent));
    vec3 side = cross(tangent, normal);
    float halfWidth = 0.5 * mix(draw.widthCount.x, draw.widthCount.y, inStrandCoord[end].y);
    for (int across = 0; across < 2; ++across) {
      vec3 corner = x + side * (across == 0 ? -halfWidth : halfWidth);
      gl_Position = draw.viewProjection * vec4(corner, 1.0);
      outTangent = tangent;
      outNormal = normal;
      outWorld = corner;
      outStrandCoord = inStrandCoord[end];
      EmitVertex();
    }
  }
  EndPrimitive();
}
