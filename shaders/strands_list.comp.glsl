// The compute rasterizer, between its passes, in one workgroup: the tiles the raster pass marked,
// listed in order, those that meet the head's area first (shared.h TilesHeader), and their counts
// as the two resolves' indirect dispatches.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kListLocalSize) in;
layout(push_constant) uniform Push {
  DrawParams draw;
  uvec4 headArea; // at kDrawPassOffset: the pixels the head pass rendered
};
#include "strands_tiles.glsl"
#define LOOP_PROBE_BINDING kBindingRasterLoopProbe
#include "loop_probe.glsl"

// Whether the tile has a pixel in headArea.
bool tileMeetsHeadArea(uint tile) {
  uvec2 low = uvec2(tile % tileGrid().x, tile / tileGrid().x) * kResolveLocalSize, high = low + kResolveLocalSize;
  return all(lessThan(low, headArea.zw)) && all(greaterThan(high, headArea.xy));
}

shared uint nearStart[kListLocalSize], otherStart[kListLocalSize], nearTotal;

void main() {
  uint count = tileCount(), lane = gl_LocalInvocationIndex;
  uint chunk = (count + kListLocalSize - 1u) / kListLocalSize;
  uint first = min(lane * chunk, count), end = min(first + chunk, count);
  uint near = 0u, other = 0u;
  for (uint t = first; t < end; ++t) {
    bool marked = tiles.data[t] != 0u, meets = tileMeetsHeadArea(t);
    near += marked && meets ? 1u : 0u;
    other += marked && !meets ? 1u : 0u;
  }
  nearStart[lane] = near;
  otherStart[lane] = other;
  barrier();
  if (lane == 0u) { // 64 partial counts: a serial scan is the simplest, and costs nothing here
    uint nearSum = 0u, otherSum = 0u;
    for (uint i = 0u; i < kListLocalSize; ++i) {
      uint n = nearStart[i], o = otherStart[i];
      nearStart[i] = nearSum;
      otherStart[i] = otherSum;
      nearSum += n;
      otherSum += o;
    }
    tiles.header.listed = nearSum + otherSum;
    tiles.header.nearHead = nearTotal = nearSum;
    // Each resolve loops over the tiles past 65535 workgroups.
    tiles.header.dispatch = uint[3](min(nearSum, 65535u), 1u, 1u);
    tiles.header.headlessDispatch = uint[3](min(otherSum, 65535u), 1u, 1u);
  }
  barrier();
  uint nearSlot = count + nearStart[lane], otherSlot = count + nearTotal + otherStart[lane];
  for (uint t = first; t < end; ++t) {
    if (tiles.data[t] == 0u) continue;
    if (tileMeetsHeadArea(t))
      tiles.data[nearSlot++] = t;
    else
      tiles.data[otherSlot++] = t;
  }
  probeLoopPasses();
}
