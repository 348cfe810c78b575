// The error metrics of docs/NUMERICS.md as pure functions over particle data, so the same code
// scores the GPU solver, the CPU references and any experiment: inextensibility, trajectory error
// against a reference, energy from the realized velocity, the pendulum period, penetration into
// spheres, and non-finite values. Positions are double (convert GPU float data with
// splitParticles). Strands are (first, count) ranges into the particle arrays, as gpu::Strand
// holds them; restLengths follow StrandSet: one per particle, the segment ending at that particle
// (the root's entry is unused). Per-frame quantities go into small accumulator structs.
#pragma once
#include "scene.h"
#include "shared.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace hair {

struct StrandRange {
  uint32_t first = 0;
  uint32_t count = 0; // particles, root included
};
std::vector<StrandRange> strandRanges(const std::vector<gpu::Strand>& strands);

// GPU layout (xyz position, w inverse mass) to double positions and inverse masses.
struct ParticleArrays {
  std::vector<glm::dvec3> positions;
  std::vector<double> inverseMasses;
};
ParticleArrays splitParticles(std::span<const glm::vec4> particles);

// Inextensibility, e_i = |x_i - x_{i-1}| / l_i - 1 over every segment of every frame added, and the
// total-length error |sum |x_i - x_{i-1}| / sum l_i - 1| per strand and frame.
struct StretchAccumulator {
  double maxAbsStretch = 0.0;
  double sumSquaredStretch = 0.0;
  uint64_t segments = 0;
  double maxTotalLengthError = 0.0;
};
void addStretchFrame(StretchAccumulator& accumulator, std::span<const glm::dvec3> positions,
                     std::span<const double> restLengths, std::span<const StrandRange> strands);
double rmsStretch(const StretchAccumulator& accumulator); // 0 with no segments

// E_pos = sqrt(mean over frames and non-root particles of |x - x_ref|^2 / L^2), L the strand's rest
// length (roots are prescribed, so they would only dilute the mean). Tip error: the largest
// |x_tip - x_ref,tip| of the last frame added, in metres and as a fraction of L.
struct TrajectoryErrorAccumulator {
  double sumSquaredRelative = 0.0;
  uint64_t samples = 0;
  double lastTipErrorMeters = 0.0;
  double lastTipErrorRelative = 0.0;
};
void addTrajectoryFrame(TrajectoryErrorAccumulator& accumulator, std::span<const glm::dvec3> positions,
                        std::span<const glm::dvec3> reference, std::span<const double> restLengths,
                        std::span<const StrandRange> strands);
double positionError(const TrajectoryErrorAccumulator& accumulator); // E_pos; 0 with no samples

// E = sum 1/2 m |u|^2 - m g.x over particles with inverse mass > 0, u = (x_new - x_old) / dt the
// realized velocity (DFTL's stored velocity is not the motion). Potential is zero at x = 0: pick the
// origin so E(0) is well away from zero before taking ratios.
double realizedEnergy(std::span<const glm::dvec3> oldPositions, std::span<const glm::dvec3> newPositions,
                      std::span<const double> inverseMasses, glm::dvec3 gravity, double dtSeconds);

// E(t)/E(0): the first energy added is E(0); tracks the latest ratio and the worst |ratio - 1|.
struct EnergyRatioAccumulator {
  double initialEnergy = std::numeric_limits<double>::quiet_NaN();
  double latestRatio = 1.0;
  double maxDeviation = 0.0;
};
void addEnergy(EnergyRatioAccumulator& accumulator, double energy);

// Mean period of a sampled oscillation (e.g. a tip coordinate, sampled every sampleSeconds) from
// its upward crossings of `level`, located by linear interpolation; NaN with fewer than two.
double periodFromCrossings(std::span<const double> samples, double sampleSeconds, double level = 0.0);
// T = 4 sqrt(L/g) K(sin(theta0/2)): the exact period of a simple pendulum of amplitude theta0.
double simplePendulumPeriod(double lengthMeters, double gravity, double amplitudeRadians);

// Particles strictly inside any sphere (same space as the positions), and the deepest one's depth
// (radius - distance to centre). Particles with inverse mass 0 are skipped when inverseMasses is
// non-empty: roots sit on the scalp, often inside the collider by design.
struct Penetration {
  double maxDepthMeters = 0.0;
  uint64_t count = 0;
};
Penetration measurePenetration(std::span<const glm::dvec3> positions, std::span<const SphereCollider> spheres,
                               std::span<const double> inverseMasses = {});

// Particles with any NaN or infinite coordinate.
uint64_t countNonFinite(std::span<const glm::dvec3> positions);
// max |x_new - x_old| / dt over particles whose positions are finite in both frames.
double maxRealizedSpeed(std::span<const glm::dvec3> oldPositions, std::span<const glm::dvec3> newPositions,
                        double dtSeconds);

} // namespace hair
