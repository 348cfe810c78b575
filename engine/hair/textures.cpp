// Procedural textures from an integer hash: per-strand columns with smooth value noise along v.
#include "textures.h"

#include <algorithm>
#include <cmath>

namespace hair {
namespace {

// A 32-bit integer hash (PCG output permutation).
uint32_t hash32(uint32_t x) {
  uint32_t state = x * 747796405u + 2891336453u;
  uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

// Hash of three integers, mapped to [0, 1).
double hash01(uint32_t seed, uint32_t a, uint32_t b) {
  return hash32(hash32(hash32(seed) ^ a) ^ b) / 4294967296.0;
}

// Smooth 1D value noise along v for column `u`, in [0, 1), `cells` lattice cells over the texture.
double valueNoise(uint32_t seed, uint32_t u, double v, uint32_t cells) {
  double x = v * cells;
  uint32_t cell = uint32_t(std::floor(x));
  double t = x - cell;
  double s = t * t * (3.0 - 2.0 * t);
  return hash01(seed, u, cell % cells) * (1.0 - s) + hash01(seed, u, (cell + 1) % cells) * s;
}

uint8_t unorm8(double value) { return uint8_t(std::lround(std::clamp(value, 0.0, 1.0) * 255.0)); }

} // namespace

std::vector<uint8_t> makeStrandTexture(const MaterialSettings& material) {
  std::vector<uint8_t> texels(kTextureSize * kTextureSize * 4);
  uint32_t seed = material.textureSeed;
  for (uint32_t y = 0; y < kTextureSize; ++y)
    for (uint32_t x = 0; x < kTextureSize; ++x) {
      double v = (y + 0.5) / kTextureSize;
      double noise = std::pow(hash01(seed + 1, x, y), 3.0); // sparse bright sparkles
      double jitter1 = (hash01(seed + 2, x, 0) - 0.5) * 2.0 * material.shiftJitter;
      double jitter2 = (hash01(seed + 3, x, 0) - 0.5) * 2.0 * material.shiftJitter;
      double shift1 = material.primaryShift + jitter1 + 0.25 * material.shiftJitter * (valueNoise(seed + 4, x, v, 8) - 0.5);
      double shift2 = material.secondaryShift + jitter2;
      double gloss = 0.55 + 0.45 * valueNoise(seed + 5, x, v, 6);
      uint8_t* texel = &texels[(y * kTextureSize + x) * 4];
      texel[0] = unorm8(noise);
      texel[1] = unorm8(0.5 * shift1 + 0.5);
      texel[2] = unorm8(0.5 * shift2 + 0.5);
      texel[3] = unorm8(gloss);
    }
  return texels;
}

std::vector<uint8_t> makeBaseTexture(const MaterialSettings& material) {
  std::vector<uint8_t> texels(kTextureSize * kTextureSize * 4);
  uint32_t seed = material.textureSeed;
  for (uint32_t y = 0; y < kTextureSize; ++y)
    for (uint32_t x = 0; x < kTextureSize; ++x) {
      double v = (y + 0.5) / kTextureSize;
      double strandTone = 0.75 + 0.5 * hash01(seed + 6, x, 0);     // per-strand lightness
      double along = 0.9 + 0.2 * valueNoise(seed + 7, x, v, 4);    // slow variation along it
      double rootDarkening = 0.8 + 0.2 * std::min(1.0, v * 4.0);  // a little darker at the root
      double scale = strandTone * along * rootDarkening;
      uint8_t* texel = &texels[(y * kTextureSize + x) * 4];
      for (int c = 0; c < 3; ++c) texel[c] = unorm8(material.baseColor[c] * scale);
      texel[3] = 255;
    }
  return texels;
}

} // namespace hair
