// The compute rasterizer's tiles (shared.h: kBindingTiles, TilesHeader) and where it keeps a
// sample's key. The includer declares `draw` (DrawParams).
layout(std430, binding = kBindingTiles) buffer Tiles {
  TilesHeader header;
  uint data[]; // marks, then the marked tiles in order: tileCount() each
} tiles;

uvec2 tileGrid() { return (uvec2(draw.width, draw.height) + (kResolveLocalSize - 1u)) / kResolveLocalSize; }
uint tileCount() { return tileGrid().x * tileGrid().y; }

// Where sample s of `pixel` keeps its key, with `samples` samples a pixel (shared.h
// kBindingVisibility: row-major pixels, a pixel's samples side by side).
uint keyIndex(uvec2 pixel, uint s, uint samples) { return (pixel.y * draw.width + pixel.x) * samples + s; }
