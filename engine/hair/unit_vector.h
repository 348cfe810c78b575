// The C++ twin of shaders/safe_math.glsl's packUnitVector/unpackUnitVector: a unit vector in one
// uint (octahedral map, two 16-bit snorms), as the tangent buffer stores it.
#pragma once
#include <glm/glm.hpp>
#include <glm/gtc/packing.hpp>

#include <cmath>
#include <cstdint>

namespace hair {

inline glm::vec2 signNotZero(glm::vec2 v) {
  return {v.x >= 0.0f ? 1.0f : -1.0f, v.y >= 0.0f ? 1.0f : -1.0f};
}

inline uint32_t packUnitVector(glm::vec3 n) {
  glm::vec2 p = glm::vec2(n.x, n.y) / (std::abs(n.x) + std::abs(n.y) + std::abs(n.z));
  if (n.z < 0.0f) p = (1.0f - glm::abs(glm::vec2(p.y, p.x))) * signNotZero(p);
  return glm::packSnorm2x16(p);
}

inline glm::vec3 unpackUnitVector(uint32_t packed) {
  glm::vec2 p = glm::unpackSnorm2x16(packed);
  glm::vec3 n(p, 1.0f - std::abs(p.x) - std::abs(p.y));
  if (n.z < 0.0f) {
    glm::vec2 folded = (1.0f - glm::abs(glm::vec2(n.y, n.x))) * signNotZero(glm::vec2(n.x, n.y));
    n.x = folded.x;
    n.y = folded.y;
  }
  return glm::normalize(n);
}

} // namespace hair
