// What the geometry-shader and vertex-shader expansions share besides the corner itself: their
// outputs (what strands.frag.glsl reads), the draw constants and the quad corner
// (strand_quad.glsl, which the compute rasterizer includes on its own).
layout(location = 0) out vec3 outTangent;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec3 outWorld;
layout(location = 3) out vec2 outStrandCoord;

layout(push_constant) uniform Push {
  DrawParams draw;
  vec4 headOccluder; // at kDrawPassOffset: a ball inside the head (hiddenByHead)
};

#include "safe_math.glsl"
#include "strand_quad.glsl"
