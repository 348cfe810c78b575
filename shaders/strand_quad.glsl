// One corner of a segment's camera-facing quad, shared by the geometry-shader and vertex-shader
// expansions so both draw the very same triangles. Gram-Schmidt against the view vector gives the
// quad normal N = V - T (V.T) and the side B = T x N; when T is parallel to V any perpendicular
// serves as N. `end` 0 is the segment's first particle, `across` 0 the side at -B. The outputs are
// what strands.frag.glsl reads.
layout(location = 0) out vec3 outTangent;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec3 outWorld;
layout(location = 3) out vec2 outStrandCoord;

layout(push_constant) uniform Push { DrawParams draw; };

#include "safe_math.glsl"

struct QuadCorner {
  vec4 clip;
  vec3 tangent;
  vec3 normal;
  vec3 world;
};

QuadCorner quadCorner(vec3 x, vec3 particleTangent, vec3 segmentDirection, float rootDistance, int across) {
  QuadCorner corner;
  corner.tangent = safeNormalize(particleTangent, segmentDirection);
  vec3 view = safeNormalize(draw.eye.xyz - x, vec3(0.0, 0.0, 1.0));
  corner.normal = safeNormalize(view - corner.tangent * dot(view, corner.tangent), anyPerpendicular(corner.tangent));
  vec3 side = cross(corner.tangent, corner.normal);
  float halfWidth = 0.5 * mix(draw.widthCount.x, draw.widthCount.y, rootDistance);
  corner.world = x + side * (across == 0 ? -halfWidth : halfWidth);
  corner.clip = draw.viewProjection * vec4(corner.world, 1.0);
  return corner;
}
