// The strands' buffers as the compute rasterizer reads them: through uniform texel buffer views,
// which lavapipe fetches with vector gathers (its storage-buffer reads go one lane and one
// component at a time).
layout(binding = kBindingRenderPositions) uniform samplerBuffer positionTexels;      // xyz metres
layout(binding = kBindingRenderTangents) uniform usamplerBuffer tangentTexels;       // packUnitVector
layout(binding = kBindingRenderAttributes) uniform usamplerBuffer attributeTexels;   // ParticleAttributes
layout(binding = kBindingRenderSegments) uniform usamplerBuffer segmentTexels;       // particle pairs

vec3 particlePosition(uint particle) { return texelFetch(positionTexels, int(particle)).xyz; }
vec3 particleTangent(uint particle) { return unpackUnitVector(texelFetch(tangentTexels, int(particle)).x); }
uvec2 segmentParticles(uint segment) { return texelFetch(segmentTexels, int(segment)).xy; }

ParticleAttributes particleAttributes(uint particle) {
  uvec2 texel = texelFetch(attributeTexels, int(particle)).xy;
  return ParticleAttributes(texel.x, uintBitsToFloat(texel.y));
}
