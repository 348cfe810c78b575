// The compute rasterizer's tiles (shared.h: kBindingTiles, TilesHeader). The includer declares
// `draw` (DrawParams).
layout(std430, binding = kBindingTiles) buffer Tiles {
  TilesHeader header;
  uint data[]; // marks, then the marked tiles in order: tileCount() each
} tiles;

uvec2 tileGrid() { return (uvec2(draw.width, draw.height) + (kResolveLocalSize - 1u)) / kResolveLocalSize; }
uint tileCount() { return tileGrid().x * tileGrid().y; }
