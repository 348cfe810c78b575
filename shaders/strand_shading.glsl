// Scheuermann's hair shading exactly as the slides state it (docs/SHADING.md): a scaled and biased
// Lambert term, and two Kajiya-Kay lobes on tangents shifted along N by the packed texture's
// shift1/shift2 (remapped to [-1, 1]), each with its own shininess and colour; noise masks the
// secondary lobe, gloss both; everything is modulated by the base texture and the light intensity.
// strands.frag.glsl shades a fragment with it, strands_resolve.comp.glsl a pixel of the compute
// rasterizer. The includer declares `draw` (DrawParams) and includes safe_math.glsl.
layout(constant_id = 2) const bool kSecondaryLobe = true; // kSpecSecondaryLobe
layout(std140, binding = kBindingMaterial) uniform MaterialBlock { Material material; };
layout(binding = kBindingStrandTexture) uniform sampler2D strandTexture; // R noise G shift1 B shift2 A gloss
layout(binding = kBindingBaseTexture) uniform sampler2D baseTexture;

// Kajiya-Kay: sin(T, H)^shininess, with the square root kept real under rounding.
float kajiyaKay(vec3 tangent, vec3 halfVector, float shininess) {
  float cosine = dot(tangent, halfVector);
  return pow(sqrt(max(0.0, 1.0 - cosine * cosine)), shininess);
}

// The colour of a strand at `world` with the interpolated tangent and normal; `strandCoord` x is
// the strand id in [0, 1), y the distance to the root in [0, 1]. The textures have one level, so
// level 0 is what implicit derivatives would pick too.
vec3 shadeStrand(vec3 interpolatedTangent, vec3 interpolatedNormal, vec3 world, vec2 strandCoord) {
  vec3 tangent = safeNormalize(interpolatedTangent, vec3(0.0, -1.0, 0.0));
  vec3 normal = safeNormalize(interpolatedNormal, anyPerpendicular(tangent));
  vec3 light = material.lightDirection.xyz;
  vec3 view = safeNormalize(draw.eye.xyz - world, normal);
  vec3 halfVector = safeNormalize(light + view, normal);

  vec2 uv = vec2(strandCoord.x, strandCoord.y * material.params.y);
  vec4 packed = textureLod(strandTexture, uv, 0.0);
  float noise = packed.r;
  float shift1 = packed.g * 2.0 - 1.0;
  float shift2 = packed.b * 2.0 - 1.0;
  float gloss = packed.a;
  vec3 base = textureLod(baseTexture, uv, 0.0).rgb;

  float lightDotNormal = dot(light, normal);
  float diffuse = max(0.0, material.diffuseColor.w * lightDotNormal + material.params.x);
  vec3 tangent1 = safeNormalize(tangent + normal * shift1, tangent);
  vec3 tangent2 = safeNormalize(tangent + normal * shift2, tangent);
  float specular1 = max(0.0, lightDotNormal * kajiyaKay(tangent1, halfVector, material.specularColor1.w));
  float specular2 = kSecondaryLobe ? max(0.0, lightDotNormal * kajiyaKay(tangent2, halfVector, material.specularColor2.w)) : 0.0;

  vec3 colorDiffuse = base * diffuse * material.diffuseColor.rgb;
  vec3 colorSpecular1 = base * gloss * specular1 * material.specularColor1.rgb;
  vec3 colorSpecular2 = base * gloss * noise * specular2 * material.specularColor2.rgb;
  return material.lightColor.w * material.lightColor.rgb * (colorDiffuse + colorSpecular1 + colorSpecular2);
}
