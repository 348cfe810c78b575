// Shades one fragment of a strand quad (strand_shading.glsl).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 inTangent;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec3 inWorld;
layout(location = 3) in vec2 inStrandCoord;

layout(location = 0) out vec4 outColor;

layout(push_constant) uniform Push { DrawParams draw; };

#include "safe_math.glsl"
#include "strand_shading.glsl"

void main() {
  outColor = vec4(shadeStrand(inTangent, inNormal, inWorld, inStrandCoord), 1.0);
}
