// The two textures the Scheuermann shader samples, generated procedurally and deterministically
// from the material settings and a seed: u runs across strands, v along a strand (root to tip).
#pragma once
#include "scene.h"

#include <cstdint>
#include <vector>

namespace hair {

constexpr uint32_t kTextureSize = 256;

// RGBA8: R noise (sparkle of the secondary lobe), G shift1, B shift2 (both remapped to [-1, 1]
// by the shader), A gloss.
std::vector<uint8_t> makeStrandTexture(const MaterialSettings& material);
// RGBA8 base colour; alpha is 255 (the slides leave it unused).
std::vector<uint8_t> makeBaseTexture(const MaterialSettings& material);

} // namespace hair
