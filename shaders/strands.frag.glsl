// Scheuermann's hair shading exactly as the slides state it (docs/SHADING.md): a scaled and biased
// Lambert term, and two Kajiya-Kay lobes on tangents shifted along N by the packed texture's
// shift1/shift2 (remapped to [-1, 1]), each with its own shininess and colour; noise masks the
// secondary lobe, gloss both; everything is modulated by the base texture and the light intensity.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 inTangent;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec3 inWorld;
layout(location = 3) in vec2 inStrandCoord;

layout(location = 0) out vec4 outColor;
layout(constant_id = 2) const bool kSecondaryLobe = true; // kSpecSecondaryLobe

layout(push_constant) uniform Push { DrawParams draw; };
layout(std140, binding = kBindingMaterial) uniform MaterialBlock { Material material; };
layout(binding = kBindingStrandTexture) uniform sampler2D strandTexture; // R noise G shift1 B shift2 A gloss
layout(binding = kBindingBaseTexture) uniform sampler2D baseTexture;

#include "safe_math.glsl"

// Kajiya-Kay: sin(T, H)^shininess, with the square root kept real under rounding.
float kajiyaKay(vec3 tangent, vec3 halfVector, float shininess) {
  float cosine = dot(tangent, halfVector);
  return pow(sqrt(max(0.0, 1.0 - cosine * cosine)), shininess);
}

void main() {
  vec3 tangent = safeNormalize(inTangent, vec3(0.0, -1.0, 0.0));
  vec3 normal = safeNormalize(inNormal, anyPerpendicular(tangent));
  vec3 light = material.lightDirection.xyz;
  vec3 view = safeNormalize(draw.eye.xyz - inWorld, normal);
  vec3 halfVector = safeNormalize(light + view, normal);

  vec2 uv = vec2(inStrandCoord.x, inStrandCoord.y * material.params.y);
  vec4 packed = texture(strandTexture, uv);
  float noise = packed.r;
  float shift1 = packed.g * 2.0 - 1.0;
  float shift2 = packed.b * 2.0 - 1.0;
  float gloss = packed.a;
  vec3 base = texture(baseTexture, uv).rgb;

  float lightDotNormal = dot(light, normal);
  float diffuse = max(0.0, material.diffuseColor.w * lightDotNormal + material.params.x);
  vec3 tangent1 = safeNormalize(tangent + normal * shift1, tangent);
  vec3 tangent2 = safeNormalize(tangent + normal * shift2, tangent);
  float specular1 = max(0.0, lightDotNormal * kajiyaKay(tangent1, halfVector, material.specularColor1.w));
  float specular2 = kSecondaryLobe ? max(0.0, lightDotNormal * kajiyaKay(tangent2, halfVector, material.specularColor2.w)) : 0.0;

  vec3 colorDiffuse = base * diffuse * material.diffuseColor.rgb;
  vec3 colorSpecular1 = base * gloss * specular1 * material.specularColor1.rgb;
  vec3 colorSpecular2 = base * gloss * noise * specular2 * material.specularColor2.rgb;
  vec3 color = material.lightColor.w * material.lightColor.rgb * (colorDiffuse + colorSpecular1 + colorSpecular2);
  outColor = vec4(color, 1.0);
}
