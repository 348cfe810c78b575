// The compute rasterizer, first pass: one invocation per segment rasterizes the very quad the
// geometry shader emits (strand_quad.glsl, the same two triangles) at the MSAA sample positions,
// and keeps, per sample, the nearest (depth, segment) key with a 64-bit atomicMin. Depth is the
// clip-space z / w interpolated across each triangle, as fixed-function rasterization does, and
// ties go to the lower segment, as the draw's order gives them to the first drawn. It also marks
// the tiles its walk covers; strands_list.comp.glsl lists them and strands_resolve.comp.glsl
// shades what is kept there. Lavapipe spends most of a geometry-shader frame
// setting up and binning 300k sub-pixel triangles; here a segment costs a walk over the few
// pixels it touches.
//
// A sample's key only ever decreases, so before its atomic a sample reads the key's depth half
// through the texel view the resolve reads (kBindingVisibilityIn) and skips the atomic when its
// own depth is already greater. That read is not ordered with the other invocations' atomics, so
// it may see an older key, never a nearer one than the sample's true key: a stale read only costs
// an atomic that loses. The depth half is one aligned 32-bit word, so it is never half old, half
// new. Hair is many layers deep, so most samples lose, and lavapipe, which runs the lanes' atomics
// one after another, skips most of them.
//
// Differences from the fixed-function path: a segment with a corner behind the eye (w <= 0) is
// dropped rather than clipped; edges are inclusive (a sample on the edge two triangles share is
// tested by both, to the same effect); positions are not snapped to a sub-pixel grid.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "shared.h"

layout(local_size_x = kRasterLocalSize) in;
layout(constant_id = 8) const uint kSamples = 4; // kSpecSamples: 1, 2, 4 or 8

layout(std430, binding = kBindingVisibility) buffer Visibility { uint64_t visibility[]; };
layout(binding = kBindingVisibilityIn) uniform usamplerBuffer visibilityRead; // the same keys: x segment, y depth bits

layout(push_constant) uniform Push { DrawParams draw; };

#include "safe_math.glsl"
#include "strand_texels.glsl" // the strands' buffers, read as texels
#include "strand_quad.glsl"
#include "strands_tiles.glsl"

// Vulkan's standard sample locations (the spec's table), as fractions of the pixel.
vec2 samplePosition(uint s) {
  if (kSamples == 2u) return s == 0u ? vec2(0.75, 0.75) : vec2(0.25, 0.25);
  if (kSamples == 4u) {
    const vec2 p[4] = vec2[4](vec2(0.375, 0.125), vec2(0.875, 0.375), vec2(0.125, 0.625), vec2(0.625, 0.875));
    return p[s];
  }
  if (kSamples == 8u) {
    const vec2 p[8] = vec2[8](vec2(0.5625, 0.3125), vec2(0.4375, 0.6875), vec2(0.8125, 0.5625), vec2(0.3125, 0.1875),
                              vec2(0.1875, 0.8125), vec2(0.0625, 0.4375), vec2(0.6875, 0.9375), vec2(0.9375, 0.0625));
    return p[s];
  }
  return vec2(0.5);
}

// A screen-space triangle as planes over pixel coordinates: two barycentrics (the third is one
// minus both) and the depth. A triangle of no area covers nothing.
struct Triangle {
  vec3 a; // barycentric of the first corner: dot(a, vec3(x, y, 1))
  vec3 b; // of the second
  vec3 z; // depth
};

Triangle setUp(vec3 p0, vec3 p1, vec3 p2) {
  float area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
  Triangle t;
  if (area == 0.0) {
    t.a = vec3(0.0, 0.0, -1.0);
    t.b = t.z = vec3(0.0);
    return t;
  }
  float inverse = 1.0 / area;
  // Edge functions of the edges opposite each corner, scaled so the corner itself gives 1.
  vec3 e0 = vec3(p1.y - p2.y, p2.x - p1.x, p1.x * p2.y - p2.x * p1.y) * inverse;
  vec3 e1 = vec3(p2.y - p0.y, p0.x - p2.x, p2.x * p0.y - p0.x * p2.y) * inverse;
  vec3 e2 = vec3(0.0, 0.0, 1.0) - e0 - e1;
  t.a = e0;
  t.b = e1;
  t.z = e0 * p0.z + e1 * p1.z + e2 * p2.z;
  return t;
}

// The depth at `p` when the triangle covers it, else a value that fails every test.
float depthAt(Triangle t, vec2 p) {
  vec3 q = vec3(p, 1.0);
  float a = dot(t.a, q), b = dot(t.b, q);
  return a >= 0.0 && b >= 0.0 && a + b <= 1.0 ? dot(t.z, q) : 2.0;
}

void rasterize(uint segment) {
  uvec2 particle = segmentParticles(segment);
  vec3 x[2] = vec3[2](particlePosition(particle.x), particlePosition(particle.y));
  vec3 direction = safeNormalize(x[1] - x[0], vec3(0.0, -1.0, 0.0));
  vec2 size = vec2(draw.width, draw.height);
  vec3 corner[4]; // pixels (x, y) and depth; 0, 1 the first end's sides, 2, 3 the second's
  for (int i = 0; i < 4; ++i) {
    int end = i >> 1;
    QuadCorner quad = quadCorner(x[end], particleTangent(particle[end]), direction,
                                 particleAttributes(particle[end]).rootDistance, i & 1);
    if (!(quad.clip.w > 0.0)) return;
    vec3 ndc = quad.clip.xyz / quad.clip.w;
    corner[i] = vec3((ndc.xy * 0.5 + 0.5) * size, ndc.z);
  }
  Triangle triangle0 = setUp(corner[0], corner[1], corner[2]); // the strip's two triangles
  Triangle triangle1 = setUp(corner[2], corner[1], corner[3]);

  // Walk the centre line's major axis u one pixel column (or row) at a time; in each, the minor
  // axis v spans the centre line over that column, widened by the quad's half-extent across.
  vec2 centre0 = 0.5 * (corner[0].xy + corner[1].xy), centre1 = 0.5 * (corner[2].xy + corner[3].xy);
  vec2 delta = centre1 - centre0;
  bool yMajor = abs(delta.y) > abs(delta.x);
  vec2 q0 = yMajor ? centre0.yx : centre0, q1 = yMajor ? centre1.yx : centre1, dq = q1 - q0;
  vec2 across0 = corner[1].xy - corner[0].xy, across1 = corner[3].xy - corner[2].xy;
  vec2 halfExtent = 0.5 * max(abs(yMajor ? across0.yx : across0), abs(yMajor ? across1.yx : across1));
  vec2 extent = yMajor ? size.yx : size;
  float slope = dq.x != 0.0 ? dq.y / dq.x : 0.0;
  float lineMin = min(q0.x, q1.x), lineMax = max(q0.x, q1.x);
  int u0 = int(clamp(floor(lineMin - halfExtent.x), 0.0, extent.x));
  int u1 = int(clamp(floor(lineMax + halfExtent.x), -1.0, extent.x - 1.0));
  // Mark the tiles of the walk's bounds (every row's span lies within them) for the resolve.
  int vLow = int(clamp(floor(min(q0.y, q1.y) - halfExtent.y), 0.0, extent.y));
  int vHigh = int(clamp(floor(max(q0.y, q1.y) + halfExtent.y), -1.0, extent.y - 1.0));
  uint columns = tileGrid().x;
  for (int tu = u0 / int(kResolveLocalSize); u0 <= u1 && tu <= u1 / int(kResolveLocalSize); ++tu)
    for (int tv = vLow / int(kResolveLocalSize); vLow <= vHigh && tv <= vHigh / int(kResolveLocalSize); ++tv) {
      uvec2 tile = yMajor ? uvec2(tv, tu) : uvec2(tu, tv);
      atomicOr(tiles.data[tile.y * columns + tile.x], 1u); // many segments mark a tile
    }
  uint64_t id = uint64_t(segment);
  for (int u = u0; u <= u1; ++u) {
    float a = clamp(float(u) - halfExtent.x, lineMin, lineMax);
    float b = clamp(float(u + 1) + halfExtent.x, lineMin, lineMax);
    float va = q0.y + (a - q0.x) * slope, vb = q0.y + (b - q0.x) * slope;
    int v0 = int(clamp(floor(min(va, vb) - halfExtent.y), 0.0, extent.y));
    int v1 = int(clamp(floor(max(va, vb) + halfExtent.y), -1.0, extent.y - 1.0));
    for (int v = v0; v <= v1; ++v) {
      uvec2 pixel = yMajor ? uvec2(v, u) : uvec2(u, v);
      uint base = (pixel.y * draw.width + pixel.x) * kSamples;
      float depth[kSamples];
      uint nearer = 0u; // the samples the segment covers, nearer than their keys' depth when read
      for (uint s = 0u; s < kSamples; ++s) {
        vec2 p = vec2(pixel) + samplePosition(s);
        depth[s] = min(depthAt(triangle0, p), depthAt(triangle1, p));
        bool covered = depth[s] >= 0.0 && depth[s] <= 1.0;
        if (covered && floatBitsToUint(depth[s]) <= texelFetch(visibilityRead, int(base + s)).y) nearer |= 1u << s;
      }
      // A loop, not a branch per sample: lavapipe runs an atomic's lane loop even when no lane is
      // active, and a loop only as often as its busiest lane needs. The sample's depth is picked
      // with selects: an array indexed at run time lives in memory, one lane at a time.
      while (nearer != 0u) {
        uint s = findLSB(nearer);
        nearer &= nearer - 1u;
        float sampleDepth = depth[0];
        for (uint k = 1u; k < kSamples; ++k) sampleDepth = k == s ? depth[k] : sampleDepth;
        atomicMin(visibility[base + s], (uint64_t(floatBitsToUint(sampleDepth)) << 32) | id);
      }
    }
  }
}

void main() {
  for (uint segment = gl_GlobalInvocationID.x; segment < draw.segmentCount;
       segment += gl_NumWorkGroups.x * kRasterLocalSize)
    rasterize(segment);
}
