// A strand set on the CPU: the initial particle state and the static per-strand and per-particle
// data, laid out exactly as the GPU buffers (shaders/shared.h), plus the segment index list.
#pragma once
#include "scene.h"
#include "shared.h"

#include <vector>

namespace hair {

struct StrandSet {
  std::vector<glm::vec4> positions;   // simulation space (world minus the head origin), w = inverse mass
  std::vector<float> restLengths;     // per particle: the segment ending here (0 at roots)
  std::vector<glm::vec4> restPose;    // per particle: the rest position in head space (w unused)
  std::vector<gpu::Strand> strands;
  std::vector<gpu::ParticleAttributes> attributes;
  uint32_t particleCount() const { return uint32_t(positions.size()); }
  uint32_t strandCount() const { return uint32_t(strands.size()); }
};

// Roots spread evenly over the cap (a golden-angle spiral), each strand straight along the normal.
StrandSet growSphereCap(const StrandSettings& settings, double headRadiusMeters, const glm::dmat4& headToWorld);

// Appends one strand given by its particle positions in head space (root first). Its first `pinned`
// particles (the root at least, all of a shorter strand) ride with the head at their rest pose, with
// inverse mass 0 (Strand::pinnedCount); the others are free, with inverse mass 1.
void addStrand(StrandSet& set, const std::vector<glm::dvec3>& headSpacePoints, const glm::dmat4& headToSimulation,
               uint32_t pinned = 1);

// LINE_LIST indices: one pair of particle indices per segment.
std::vector<uint32_t> segmentIndices(const StrandSet& set);

} // namespace hair
