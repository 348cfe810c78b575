// The compute rasterizer, last pass, on the tiles the raster pass marked: per pixel, each MSAA
// sample shows the nearest strand that strands_raster.comp.glsl kept for it when that strand is
// nearer than the head there, else the head pass's own sample. Each strand is shaded once per
// pixel at the pixel centre, as a multisampled fragment shader is, with the attributes
// interpolated along its segment (perspective-correct), and every sample is clamped and
// quantized to 8 bits before the average, as a multisample resolve of an RGBA8 attachment does.
// Pixels no strand covers, and tiles no segment marked, keep the head pass's resolve. Built
// three times: multisampled, for the marked tiles that meet the head's area; with -DHEADLESS, for
// the others, where every head sample is the background at the far plane and none is read
// (lavapipe would read them all, whatever the pixel); and with -DSINGLE_SAMPLE, where the head
// pass drew into the resolved image itself over the whole target, so every tile meets its area.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#include "shared.h"

layout(local_size_x = kResolveLocalSize, local_size_y = kResolveLocalSize) in;
layout(constant_id = 8) const uint kSamples = 4; // kSpecSamples: 1, 2, 4 or 8

layout(binding = kBindingVisibilityIn) uniform usamplerBuffer visibility; // x segment, y depth bits
#ifdef SINGLE_SAMPLE
layout(binding = kBindingHeadDepth) uniform texture2D headDepth;
#else
layout(binding = kBindingHeadColor) uniform texture2DMS headColor;
layout(binding = kBindingHeadDepth) uniform texture2DMS headDepth;
#endif
layout(binding = kBindingResolved, rgba8) uniform image2D resolved;

layout(push_constant) uniform Push {
  DrawParams draw;
  uvec4 headArea; // at kDrawPassOffset: the pixels the head pass rendered
};

#include "safe_math.glsl"
#include "strand_texels.glsl" // the strands' buffers, read as texels
#include "strand_quad.glsl"
#include "strand_shading.glsl"
#include "strands_tiles.glsl"
#define LOOP_PROBE_BINDING kBindingRasterLoopProbe
#include "loop_probe.glsl"

// The head pass renders only headArea (renderer.cpp headArea); outside it the resolved
// image holds the background, to which it was cleared, and the head's depth is the far plane.
bool inHeadArea(ivec2 pixel) {
  return all(greaterThanEqual(uvec2(pixel), headArea.xy)) && all(lessThan(uvec2(pixel), headArea.zw));
}

// The head's colour at sample s; `resolvedHead` is the resolved image's pixel before this pass
// writes it (where the head pass drew into it itself, or outside its area, the head's colour).
vec3 headSample(ivec2 pixel, int s, vec3 resolvedHead) {
#if defined(SINGLE_SAMPLE) || defined(HEADLESS)
  return resolvedHead;
#else
  return inHeadArea(pixel) ? texelFetch(headColor, pixel, s).rgb : resolvedHead;
#endif
}

float headSampleDepth(ivec2 pixel, int s) {
#ifdef HEADLESS
  return 1.0;
#else
  // The single-sample texelFetch's third argument is the level, 0.
  return inHeadArea(pixel) ? texelFetch(headDepth, pixel, s).r : 1.0;
#endif
}

// The segment's colour at the pixel centre, clamped and quantized as an RGBA8 sample.
vec3 shadeSegment(uint segment, vec2 centre) {
  uvec2 particle = segmentParticles(segment);
  vec3 x0 = particlePosition(particle.x), x1 = particlePosition(particle.y);
  vec3 direction = safeNormalize(x1 - x0, vec3(0.0, -1.0, 0.0));
  StrandFrame frame0 = strandFrame(x0, particleTangent(particle.x), direction);
  StrandFrame frame1 = strandFrame(x1, particleTangent(particle.y), direction);
  vec4 clip0 = draw.viewProjection * vec4(x0, 1.0), clip1 = draw.viewProjection * vec4(x1, 1.0);
  vec2 size = vec2(draw.width, draw.height);
  vec2 screen0 = (clip0.xy / clip0.w * 0.5 + 0.5) * size, screen1 = (clip1.xy / clip1.w * 0.5 + 0.5) * size;
  vec2 delta = screen1 - screen0;
  float onScreen = clamp(dot(centre - screen0, delta) / max(dot(delta, delta), 1e-12), 0.0, 1.0);
  float t = onScreen / clip1.w / ((1.0 - onScreen) / clip0.w + onScreen / clip1.w); // perspective-correct
  ParticleAttributes attributes0 = particleAttributes(particle.x), attributes1 = particleAttributes(particle.y);
  vec2 strandCoord = vec2((float(attributes0.strandIndex) + 0.5) / draw.widthCount.z,
                          mix(attributes0.rootDistance, attributes1.rootDistance, t));
  vec3 color = shadeStrand(mix(frame0.tangent, frame1.tangent, t), mix(frame0.normal, frame1.normal, t),
                           mix(x0, x1, t), strandCoord);
  return round(clamp(color, 0.0, 1.0) * 255.0) / 255.0;
}

void resolveTile(uint tile) {
  uvec2 grid = tileGrid();
  ivec2 pixel = ivec2(uvec2(tile % grid.x, tile / grid.x) * kResolveLocalSize + gl_LocalInvocationID.xy);
  if (pixel.x >= int(draw.width) || pixel.y >= int(draw.height)) return;
  // Each sample's segment, or all ones where the head is nearer; the head's samples are summed as
  // they are read. The arrays are indexed by constants once the sample loops unroll, and picked
  // from with selects: lavapipe keeps an array indexed at run time in memory, one lane at a time.
  uint key[kSamples];
  uint strands = 0u; // the samples a strand shows
  vec3 sum = vec3(0.0), resolvedHead = imageLoad(resolved, pixel).rgb;
  for (uint s = 0u; s < kSamples; ++s) {
    // All ones (no strand) has a NaN depth, which fails the test.
    uvec2 texel = texelFetch(visibility, int(keyIndex(uvec2(pixel), s, kSamples))).xy;
    bool strand = uintBitsToFloat(texel.y) < headSampleDepth(pixel, int(s));
    key[s] = strand ? texel.x : 0xFFFFFFFFu;
    strands |= strand ? 1u << s : 0u;
    if (!strand) sum += headSample(pixel, int(s), resolvedHead);
  }
  if (strands == 0u) return;
  // Each distinct segment is shaded once and weighted by the samples that show it. Lavapipe runs
  // both sides of a branch for all its lanes, but a loop only as often as its busiest lane needs,
  // when its end is tested at the bottom too (strands_raster.comp.glsl says why).
  while (strands != 0u) {
    uint first = findLSB(strands), segment = key[0];
    for (uint s = 1u; s < kSamples; ++s) segment = s == first ? key[s] : segment;
    uint same = 0u;
    for (uint s = 0u; s < kSamples; ++s) same |= key[s] == segment ? 1u << s : 0u;
    strands &= ~same;
    sum += float(bitCount(same)) * shadeSegment(segment, vec2(pixel) + 0.5);
    if (strands == 0u) break;
  }
  imageStore(resolved, pixel, vec4(sum / float(kSamples), 1.0));
}

// One workgroup per tile of its part of the list strands_list.comp.glsl made: the tiles that meet
// the head's area, or with -DHEADLESS the rest. The end is tested at the bottom too, or a last
// pass with no lane active would run a whole tile's work.
void main() {
#ifdef HEADLESS
  uint begin = tiles.header.nearHead, end = tiles.header.listed;
#else
  uint begin = 0u, end = tiles.header.nearHead;
#endif
  uint list = tileCount() + begin;
  for (uint k = gl_WorkGroupID.x; begin + k < end; k += gl_NumWorkGroups.x) {
    resolveTile(tiles.data[list + k]);
    if (begin + k + gl_NumWorkGroups.x >= end) break;
  }
  probeLoopPasses();
}
