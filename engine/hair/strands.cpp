// Strand sets and the sphere-cap emitter.
#include "strands.h"

#include <algorithm>
#include <cmath>

namespace hair {

void addStrand(StrandSet& set, const std::vector<glm::dvec3>& points, const glm::dmat4& headToWorld, uint32_t pinned) {
  gpu::Strand strand = {};
  strand.firstParticle = set.particleCount();
  strand.particleCount = uint32_t(points.size());
  strand.pinnedCount = std::clamp(pinned, std::min(strand.particleCount, 1u), strand.particleCount);
  uint32_t strandIndex = set.strandCount();
  if (!points.empty()) {
    strand.rootLocal = glm::vec4(glm::vec3(points[0]), 1.0f);
    glm::dvec3 direction = points.size() > 1 ? points[1] - points[0] : points[0];
    double length = glm::length(direction);
    strand.directionLocal = glm::vec4(glm::vec3(length > 0 ? direction / length : glm::dvec3(0, -1, 0)), 0.0f);
  }
  double total = 0.0;
  std::vector<double> along(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i) along[i] = total += glm::length(points[i] - points[i - 1]);
  for (size_t i = 0; i < points.size(); ++i) {
    glm::dvec3 world = glm::dvec3(headToWorld * glm::dvec4(points[i], 1.0));
    set.positions.push_back(glm::vec4(glm::vec3(world), i < strand.pinnedCount ? 0.0f : 1.0f));
    set.restLengths.push_back(i == 0 ? 0.0f : float(along[i] - along[i - 1]));
    set.restPose.push_back(glm::vec4(glm::vec3(points[i]), 0.0f));
    set.attributes.push_back({strandIndex, total > 0 ? float(along[i] / total) : 0.0f});
  }
  set.strands.push_back(strand);
}

StrandSet growSphereCap(const StrandSettings& settings, double headRadiusMeters, const glm::dmat4& headToWorld) {
  StrandSet set;
  glm::dvec3 axis = glm::normalize(settings.regionAxis);
  glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  glm::dvec3 u = glm::normalize(glm::cross(axis, helper));
  glm::dvec3 v = glm::cross(axis, u);
  double minCos = std::cos(glm::radians(settings.regionAngleDegrees));
  double goldenAngle = M_PI * (3.0 - std::sqrt(5.0));
  uint32_t particles = settings.particlesPerStrand;
  double segment = particles > 1 ? settings.lengthMeters / (particles - 1) : 0.0;
  std::vector<glm::dvec3> points(particles);
  for (uint32_t s = 0; s < settings.count; ++s) {
    // Equal-area spacing: cos(polar) uniform over [minCos, 1].
    double cosPolar = 1.0 - (1.0 - minCos) * (s + 0.5) / settings.count;
    double sinPolar = std::sqrt(std::max(0.0, 1.0 - cosPolar * cosPolar));
    double azimuth = goldenAngle * s;
    glm::dvec3 normal = axis * cosPolar + (u * std::cos(azimuth) + v * std::sin(azimuth)) * sinPolar;
    for (uint32_t i = 0; i < particles; ++i)
      points[i] = normal * (headRadiusMeters + segment * i);
    addStrand(set, points, headToWorld, settings.pinned);
  }
  return set;
}

std::vector<uint32_t> segmentIndices(const StrandSet& set) {
  std::vector<uint32_t> indices;
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 1; i < strand.particleCount; ++i) {
      indices.push_back(strand.firstParticle + i - 1);
      indices.push_back(strand.firstParticle + i);
    }
  return indices;
}

} // namespace hair
