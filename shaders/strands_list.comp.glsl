// The compute rasterizer, between its passes, in one workgroup: the tiles the raster pass marked,
// listed in order, and their count as the resolve's indirect dispatch.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kListLocalSize) in;
layout(push_constant) uniform Push { DrawParams draw; };
#include "strands_tiles.glsl"
#define LOOP_PROBE_BINDING kBindingRasterLoopProbe
#include "loop_probe.glsl"

shared uint chunkStart[kListLocalSize];

void main() {
  uint count = tileCount(), lane = gl_LocalInvocationIndex;
  uint chunk = (count + kListLocalSize - 1u) / kListLocalSize;
  uint first = min(lane * chunk, count), end = min(first + chunk, count);
  uint marked = 0u;
  for (uint t = first; t < end; ++t) marked += tiles.data[t];
  chunkStart[lane] = marked;
  barrier();
  if (lane == 0u) { // 64 partial counts: a serial scan is the simplest, and costs nothing here
    uint sum = 0u;
    for (uint i = 0u; i < kListLocalSize; ++i) {
      uint n = chunkStart[i];
      chunkStart[i] = sum;
      sum += n;
    }
    tiles.header.listed = sum;
    tiles.header.dispatch[0] = min(sum, 65535u); // the resolve loops over the rest
    tiles.header.dispatch[1] = 1u;
    tiles.header.dispatch[2] = 1u;
  }
  barrier();
  uint slot = count + chunkStart[lane];
  for (uint t = first; t < end; ++t)
    if (tiles.data[t] != 0u) tiles.data[slot++] = t;
  probeLoopPasses();
}
