// The head: an opaque Lambert surface lit by the material's light.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 inNormal;
layout(location = 0) out vec4 outColor;
layout(std140, binding = kBindingMaterial) uniform MaterialBlock { Material material; };

void main() {
  vec3 normal = normalize(inNormal);
  float lambert = max(0.0, dot(normal, material.lightDirection.xyz));
  vec3 albedo = material.headColor.rgb;
  vec3 color = albedo * (material.params.z + material.lightColor.w * material.lightColor.rgb * lambert);
  outColor = vec4(color, 1.0);
}
