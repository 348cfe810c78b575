// The compute rasterizer, first pass: one invocation per segment rasterizes the very quad the
// geometry shader emits (strand_quad.glsl, the same two triangles) at the MSAA sample positions,
// and keeps, per sample, the nearest (depth, segment) key with a 64-bit atomicMin. Depth is the
// clip-space z / w interpolated across each triangle, as fixed-function rasterization does, and
// ties go to the lower segment, as the draw's order gives them to the first drawn. It also marks
// the tiles its walk covers; strands_list.comp.glsl lists them and strands_resolve.comp.glsl
// shades what is kept there. Where the device ends an invocation's loops after a number of passes
// (DrawParams::walkBudget: lavapipe), a walk that could run past its share is deferred, in boxes,
// to this shader's other build, the chunk pass (-DCHUNK_PASS), an invocation a box; every
// invocation ends with the loop probe (loop_probe.glsl), which counts it if the device cut any of
// its loops short all the same. Lavapipe spends most of a geometry-shader frame setting up and
// binning 300k sub-pixel triangles; here a segment costs a walk over the few pixels it touches.
//
// A sample's key only ever decreases, so before its atomic a sample reads the key's depth half
// (one 32-bit word a texel, kBindingVisibilityIn) and skips the atomic when its own depth is
// already greater. That read is not ordered with the other invocations' atomics, so it may see an
// older key, never a nearer one than the sample's true key: a stale read only costs an atomic that
// loses. The depth half is one aligned 32-bit word, so it is never half old, half new. Hair is many
// layers deep, so most samples lose, and lavapipe, which runs the lanes' atomics one after another,
// skips most of them.
//
// Written for how llvmpipe runs a SIMD group of 8 lanes: an `if` only masks lanes, so its body
// runs whatever the condition; a loop runs until no lane is left in it, and its body at least once.
// A loop whose lanes leave at different times therefore also tests its end at the bottom of the
// body: with the test at the top only, the last pass, in which every lane leaves, would run the
// whole body with no lane active. The atomics of a column's pixels go in one loop per run of
// pixels, not one per pixel, so that a run whose samples all lose pays for that loop's body once.
//
// Differences from the fixed-function path: a segment with a corner behind the eye (w <= 0) is
// dropped rather than clipped; edges are inclusive (a sample on the edge two triangles share is
// tested by both, to the same effect). As there, the corners are snapped to the device's sub-pixel
// grid and the depth planes set up through a corner (setUp), but in this code's arithmetic.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "shared.h"

layout(local_size_x = kRasterLocalSize) in;
layout(constant_id = 8) const uint kSamples = 4; // kSpecSamples: 1, 2, 4 or 8
// kSpecSubpixelBits: the device's subPixelPrecisionBits. Fixed-function rasterization snaps a
// vertex to a grid of 2^-bits pixel (llvmpipe: 8 bits, rounding to nearest), and so do the corners
// here: against the geometry shader's image, the default scene's pixels more than 32 levels off
// are 0.0039% with it and 0.0131% without (480x270, 4x, lavapipe; setUp's depth planes as they are).
layout(constant_id = 14) const uint kSubpixelBits = 8;
const uint kRunPixels = 32u / kSamples; // pixels whose samples fit one 32-bit mask

layout(std430, binding = kBindingVisibility) buffer Visibility { uint64_t visibility[]; };
// The same keys as 32-bit words (R32UI): word 2k + 1 is key k's depth half.
layout(binding = kBindingVisibilityIn) uniform usamplerBuffer visibilityRead;
layout(std430, binding = kBindingRasterChunks) buffer RasterChunks {
  RasterChunksHeader header;
  uint segments[]; // the deferred segments: room for every segment
} chunks;

layout(push_constant) uniform Push {
  DrawParams draw;
  vec4 headOccluder; // at kDrawPassOffset: a ball inside the head (hiddenByHead)
};

#include "safe_math.glsl"
#include "strand_texels.glsl" // the strands' buffers, read as texels
#include "strand_quad.glsl"
#include "strands_tiles.glsl"
#define LOOP_PROBE_BINDING kBindingRasterLoopProbe
#include "loop_probe.glsl"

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
  float dx10 = p1.x - p0.x, dy10 = p1.y - p0.y, dx20 = p2.x - p0.x, dy20 = p2.y - p0.y;
  float area = dx10 * dy20 - dy10 * dx20;
  Triangle t;
  if (area == 0.0) {
    t.a = vec3(0.0, 0.0, -1.0);
    t.b = t.z = vec3(0.0);
    return t;
  }
  float inverse = 1.0 / area;
  // Edge functions of the edges opposite each corner, scaled so the corner itself gives 1.
  vec3 e0 = vec3(p1.y - p2.y, p2.x - p1.x, p1.x * p2.y - p2.x * p1.y) * inverse;
  vec3 e1 = vec3(dy20, -dx20, p2.x * p0.y - p0.x * p2.y) * inverse;
  t.a = e0;
  t.b = e1;
  // The depth as fixed-function set-up makes it: gradients from the corners' differences, and a
  // plane through the first corner. The barycentric planes' blend (e0 z0 + e1 z1 + e2 z2) is the
  // same plane in exact arithmetic, but its terms, some thousands for a triangle a fraction of a
  // pixel wide, cancel, and near-ties between strands then went the other way: against the
  // geometry shader's image, 0.354% of the default scene's pixels were more than 32 levels off,
  // and 0.0039% this way (480x270, 4x, lavapipe).
  float dz10 = p1.z - p0.z, dz20 = p2.z - p0.z;
  float dzdx = (dz10 * dy20 - dz20 * dy10) * inverse, dzdy = (dz20 * dx10 - dz10 * dx20) * inverse;
  t.z = vec3(dzdx, dzdy, p0.z - (dzdx * p0.x + dzdy * p0.y));
  return t;
}

// The depth at `p` when the triangle covers it, else a value that fails every test.
float depthAt(Triangle t, vec2 p) {
  vec3 q = vec3(p, 1.0);
  float a = dot(t.a, q), b = dot(t.b, q);
  return a >= 0.0 && b >= 0.0 && a + b <= 1.0 ? dot(t.z, q) : 2.0;
}

// Sample s of `pixel`: the nearer of the two triangles' depths there (2 when neither covers it).
// The position is picked with selects: s may vary by lane, and a constant array indexed at run
// time would sit in memory, read one lane at a time.
float sampleDepth(Triangle t0, Triangle t1, uvec2 pixel, uint s) {
  vec2 offset = samplePosition(0u);
  for (uint k = 1u; k < kSamples; ++k) offset = k == s ? samplePosition(k) : offset;
  vec2 p = vec2(pixel) + offset;
  return min(depthAt(t0, p), depthAt(t1, p));
}

// An upper bound on the loop passes of a walk over `columns` columns of at most `span` pixels each,
// and its tile marks over `rows` rows: each column's runs, each run's pixels and atomics.
float walkPasses(float columns, float span, float rows) {
  float run = float(kRunPixels), perRun = 1.0 + run * (1.0 + float(kSamples));
  float marks = (columns / float(kResolveLocalSize) + 2.0) * (rows / float(kResolveLocalSize) + 2.0);
  return marks + columns * (1.0 + ceil(span / run) * perRun);
}

// The boxes a deferred walk over columns u0..u1 and rows v0..v1 (at most `span` of them a column) is
// cut into, each to fit half the walk budget: `columns` by `rows` pixels, `across` by `down` boxes.
// The raster pass and the chunk pass compute them alike, from the same segment.
struct Boxes {
  int columns, rows;
  uint across, down;
};

Boxes walkBoxes(int u0, int u1, int v0, int v1, float span) {
  Boxes boxes;
  boxes.rows = 16 * int(kRunPixels);
  float perColumn = walkPasses(1.0, min(span, float(boxes.rows)), float(boxes.rows)) - 1.0;
  boxes.columns = max(1, int(0.5 * float(draw.walkBudget) / perColumn) - 2);
  boxes.across = uint((u1 - u0) / boxes.columns + 1);
  boxes.down = uint((v1 - v0) / boxes.rows + 1);
  return boxes;
}

#ifndef CHUNK_PASS
// Hands the segment to the chunk pass, whose indirect dispatch has a row of invocations, one a box,
// for each segment deferred (in rows of 65535 at most, then layers).
void deferWalk(uint segment, Boxes boxes) {
  uint entry = atomicAdd(chunks.header.count, 1u);
  if (entry >= draw.segmentCount) return; // never: the raster pass takes each segment once
  chunks.segments[entry] = segment;
  atomicMax(chunks.header.dispatch[0], (boxes.across * boxes.down + kRasterLocalSize - 1u) / kRasterLocalSize);
  atomicMax(chunks.header.dispatch[1], min(entry + 1u, 65535u));
  atomicMax(chunks.header.dispatch[2], entry / 65535u + 1u);
}
#endif

// Rasterizes the segment's pixels. The raster pass defers a walk longer than its share of the budget
// (`share`; 0: none) to the chunk pass, which walks box `box` of it (walkBoxes).
void rasterize(uint segment, uint box, uint share) {
  uvec2 particle = segmentParticles(segment);
  vec3 x[2] = vec3[2](particlePosition(particle.x), particlePosition(particle.y));
  if (hiddenByHead(headOccluder, x[0], x[1])) return;
  vec3 direction = safeNormalize(x[1] - x[0], vec3(0.0, -1.0, 0.0));
  vec2 size = vec2(draw.width, draw.height);
  vec3 corner[4]; // pixels (x, y) and depth; 0, 1 the first end's sides, 2, 3 the second's
  for (int i = 0; i < 4; ++i) {
    int end = i >> 1;
    QuadCorner quad = quadCorner(x[end], particleTangent(particle[end]), direction,
                                 particleAttributes(particle[end]).rootDistance, i & 1);
    if (!(quad.clip.w > 0.0)) return;
    vec3 ndc = quad.clip.xyz / quad.clip.w;
    float grid = float(1u << kSubpixelBits);
    corner[i] = vec3(roundEven((ndc.xy * 0.5 + 0.5) * size * grid) / grid, ndc.z);
  }
  // The quad's bounds: a quad wholly nearer than the near plane or beyond the far one has no
  // sample in the depth range (its depths are the corners' blends), and one off the screen none on
  // it. Segments by the eye project to huge quads of which nothing shows: without this, a camera
  // inside the hair spent most of a frame walking them.
  vec3 lo = min(min(corner[0], corner[1]), min(corner[2], corner[3]));
  vec3 hi = max(max(corner[0], corner[1]), max(corner[2], corner[3]));
  if (hi.z < 0.0 || lo.z > 1.0 || any(lessThan(hi.xy, vec2(0.0))) || any(greaterThanEqual(lo.xy, size))) return;
  Triangle triangle0 = setUp(corner[0], corner[1], corner[2]); // the strip's two triangles
  Triangle triangle1 = setUp(corner[2], corner[1], corner[3]);

  // Walk the centre line's major axis u one pixel column (or row) at a time, within the quad's
  // bounds; in each, the minor axis v spans the centre line over that column, widened by the
  // quad's half-extent across.
  vec2 centre0 = 0.5 * (corner[0].xy + corner[1].xy), centre1 = 0.5 * (corner[2].xy + corner[3].xy);
  vec2 delta = centre1 - centre0;
  bool yMajor = abs(delta.y) > abs(delta.x);
  vec2 q0 = yMajor ? centre0.yx : centre0, q1 = yMajor ? centre1.yx : centre1, dq = q1 - q0;
  vec2 across0 = corner[1].xy - corner[0].xy, across1 = corner[3].xy - corner[2].xy;
  vec2 halfExtent = 0.5 * max(abs(yMajor ? across0.yx : across0), abs(yMajor ? across1.yx : across1));
  vec2 extent = yMajor ? size.yx : size;
  float slope = dq.x != 0.0 ? dq.y / dq.x : 0.0;
  float lineMin = min(q0.x, q1.x), lineMax = max(q0.x, q1.x);
  vec2 low = yMajor ? lo.yx : lo.xy, high = yMajor ? hi.yx : hi.xy; // the quad's bounds, in the walk's axes
  int u0 = int(clamp(floor(low.x), 0.0, extent.x));
  int u1 = int(clamp(floor(high.x), -1.0, extent.x - 1.0));
  int vLow = int(clamp(floor(low.y), 0.0, extent.y));
  int vHigh = int(clamp(floor(high.y), -1.0, extent.y - 1.0));
  float rows = float(vHigh - vLow + 1);
  float span = min(rows, abs(slope) * (1.0 + 2.0 * halfExtent.x) + 2.0 * halfExtent.y + 2.0); // a column's pixels
#ifdef CHUNK_PASS
  Boxes boxes = walkBoxes(u0, u1, vLow, vHigh, span);
  if (u0 > u1 || vLow > vHigh || box >= boxes.across * boxes.down) return;
  u0 += int(box % boxes.across) * boxes.columns;
  vLow += int(box / boxes.across) * boxes.rows;
  u1 = min(u1, u0 + boxes.columns - 1);
  vHigh = min(vHigh, vLow + boxes.rows - 1);
#else
  if (share != 0u && u0 <= u1 && vLow <= vHigh && walkPasses(float(u1 - u0 + 1), span, rows) > float(share)) {
    deferWalk(segment, walkBoxes(u0, u1, vLow, vHigh, span));
    return;
  }
#endif
  // Mark the tiles of the walk's bounds (every row's span lies within them) for the resolve.
  uint columns = tileGrid().x;
  int tu1 = u1 / int(kResolveLocalSize), tv1 = vHigh / int(kResolveLocalSize);
  for (int tu = u0 / int(kResolveLocalSize); u0 <= u1 && tu <= tu1; ++tu) {
    for (int tv = vLow / int(kResolveLocalSize); vLow <= vHigh && tv <= tv1; ++tv) {
      uvec2 tile = yMajor ? uvec2(tv, tu) : uvec2(tu, tv);
      atomicOr(tiles.data[tile.y * columns + tile.x], 1u); // many segments mark a tile
      if (tv == tv1) break;
    }
    if (tu == tu1) break;
  }
  uint64_t id = uint64_t(segment);
  for (int u = u0; u <= u1; ++u) {
    float a = clamp(float(u) - halfExtent.x, lineMin, lineMax);
    float b = clamp(float(u + 1) + halfExtent.x, lineMin, lineMax);
    float va = q0.y + (a - q0.x) * slope, vb = q0.y + (b - q0.x) * slope;
    int v0 = max(int(clamp(floor(min(va, vb) - halfExtent.y), 0.0, extent.y)), vLow);
    int v1 = min(int(clamp(floor(max(va, vb) + halfExtent.y), -1.0, extent.y - 1.0)), vHigh);
    // The column's span in runs of up to kRunPixels pixels: the covered samples nearer than their
    // keys (read first) collect in one mask, and the atomics run for the whole run at once.
    for (int run = v0; run <= v1; run += int(kRunPixels)) {
      int last = min(run + int(kRunPixels) - 1, v1);
      uint pending = 0u; // bit (v - run) * kSamples + s: pixel v's sample s needs an atomic
      for (int v = run; v <= last; ++v) {
        uvec2 pixel = yMajor ? uvec2(v, u) : uvec2(u, v);
        for (uint s = 0u; s < kSamples; ++s) {
          float depth = sampleDepth(triangle0, triangle1, pixel, s);
          bool covered = depth >= 0.0 && depth <= 1.0;
          // The key's depth half: one channel, so one gather.
          uint keyDepth = texelFetch(visibilityRead, int(2u * keyIndex(pixel, s, kSamples) + 1u)).x;
          if (covered && floatBitsToUint(depth) <= keyDepth) pending |= 1u << (uint(v - run) * kSamples + s);
        }
        if (v == last) break;
      }
      while (pending != 0u) { // the depth is computed again: cheaper than keeping it per sample
        uint bit = findLSB(pending);
        pending &= pending - 1u;
        uint s = bit % kSamples;
        int v = run + int(bit / kSamples);
        uvec2 pixel = yMajor ? uvec2(v, u) : uvec2(u, v);
        float depth = sampleDepth(triangle0, triangle1, pixel, s);
        atomicMin(visibility[keyIndex(pixel, s, kSamples)], (uint64_t(floatBitsToUint(depth)) << 32) | id);
        if (pending == 0u) break;
      }
      if (last == v1) break;
    }
    if (u == u1) break;
  }
}

#ifdef CHUNK_PASS
// The chunk pass: a row of invocations for each deferred segment, one a box of its walk.
void main() {
  uint entry = gl_WorkGroupID.z * 65535u + gl_WorkGroupID.y;
  if (entry < min(chunks.header.count, draw.segmentCount))
    rasterize(chunks.segments[entry], gl_GlobalInvocationID.x, 0u);
  probeLoopPasses();
}
#else
// The block of kRasterLocalSize segments workgroup `group` of `groups` (a multiple of
// kRasterInterleave) takes first: the groups in turn take a block from each of kRasterInterleave
// equal stretches of the segments, then the next block of each. llvmpipe hands each of its threads
// one contiguous share of a dispatch's workgroups, and the segments' cost varies along their order
// (the cap's strands go from the crown to the edge), so in the segments' own order one thread
// finished its share first and waited for the other: 8 threads on the 2 cores, which share the work
// out more finely, took 13% less time a frame, and since the interleave no less than 2 (10k
// strands, 1280x720, 4x; PERFORMANCE.md). Each share now takes part of every stretch. The image
// does not depend on the order (a key's ties go to the lower segment).
uint rasterBlock(uint group, uint groups) {
  uint rows = groups / kRasterInterleave;
  return (group % kRasterInterleave) * rows + group / kRasterInterleave;
}

void main() {
  uint stride = gl_NumWorkGroups.x * kRasterLocalSize;
  // Each invocation's share of the walk budget, over the segments it takes.
  uint share = draw.walkBudget / max((draw.segmentCount + stride - 1u) / stride, 1u);
  uint first = rasterBlock(gl_WorkGroupID.x, gl_NumWorkGroups.x) * kRasterLocalSize + gl_LocalInvocationID.x;
  for (uint segment = first; segment < draw.segmentCount; segment += stride) {
    rasterize(segment, 0u, share);
    if (segment + stride >= draw.segmentCount) break;
  }
  probeLoopPasses();
}
#endif
