// The per-frame metrics walk the particle arrays once and allocate nothing, so they can run every frame of a
// long benchmark. The caller keeps the arrays consistent (same sizes, ranges inside them); the
// functions assume it rather than check it, like the rest of the solver-facing code.
#include "metrics.h"

#include <algorithm>
#include <cmath>

namespace hair {
namespace {

bool isFinite(glm::dvec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

double strandRestLength(std::span<const double> restLengths, StrandRange strand) {
  double total = 0.0;
  for (uint32_t i = 1; i < strand.count; ++i)
    total += restLengths[strand.first + i];
  return total;
}

} // namespace

std::vector<StrandRange> strandRanges(const std::vector<gpu::Strand>& strands) {
  std::vector<StrandRange> ranges;
  for (const gpu::Strand& strand : strands)
    ranges.push_back({strand.firstParticle, strand.particleCount});
  return ranges;
}

ParticleArrays splitParticles(std::span<const glm::vec4> particles) {
  ParticleArrays arrays;
  for (const glm::vec4& particle : particles) {
    arrays.positions.push_back(glm::dvec3(glm::vec3(particle)));
    arrays.inverseMasses.push_back(particle.w);
  }
  return arrays;
}

void addStretchFrame(StretchAccumulator& accumulator, std::span<const glm::dvec3> positions,
                     std::span<const double> restLengths, std::span<const StrandRange> strands) {
  for (StrandRange strand : strands) {
    double length = 0.0, restLength = 0.0;
    for (uint32_t i = 1; i < strand.count; ++i) {
      uint32_t k = strand.first + i;
      double segment = glm::length(positions[k] - positions[k - 1]);
      double stretch = segment / restLengths[k] - 1.0;
      accumulator.maxAbsStretch = std::max(accumulator.maxAbsStretch, std::abs(stretch));
      accumulator.sumSquaredStretch += stretch * stretch;
      accumulator.segments += 1;
      length += segment;
      restLength += restLengths[k];
    }
    if (restLength > 0.0)
      accumulator.maxTotalLengthError = std::max(accumulator.maxTotalLengthError, std::abs(length / restLength - 1.0));
  }
}

double rmsStretch(const StretchAccumulator& accumulator) {
  return accumulator.segments == 0 ? 0.0 : std::sqrt(accumulator.sumSquaredStretch / double(accumulator.segments));
}

void addTrajectoryFrame(TrajectoryErrorAccumulator& accumulator, std::span<const glm::dvec3> positions,
                        std::span<const glm::dvec3> reference, std::span<const double> restLengths,
                        std::span<const StrandRange> strands) {
  accumulator.lastTipErrorMeters = 0.0;
  accumulator.lastTipErrorRelative = 0.0;
  for (StrandRange strand : strands) {
    if (strand.count < 2) continue;
    double length = strandRestLength(restLengths, strand);
    for (uint32_t i = 1; i < strand.count; ++i) {
      glm::dvec3 offset = positions[strand.first + i] - reference[strand.first + i];
      accumulator.sumSquaredRelative += glm::dot(offset, offset) / (length * length);
      accumulator.samples += 1;
    }
    uint32_t tip = strand.first + strand.count - 1;
    double tipError = glm::length(positions[tip] - reference[tip]);
    accumulator.lastTipErrorMeters = std::max(accumulator.lastTipErrorMeters, tipError);
    accumulator.lastTipErrorRelative = std::max(accumulator.lastTipErrorRelative, tipError / length);
  }
}

double positionError(const TrajectoryErrorAccumulator& accumulator) {
  return accumulator.samples == 0 ? 0.0 : std::sqrt(accumulator.sumSquaredRelative / double(accumulator.samples));
}

double realizedEnergy(std::span<const glm::dvec3> oldPositions, std::span<const glm::dvec3> newPositions,
                      std::span<const double> inverseMasses, glm::dvec3 gravity, double dtSeconds) {
  double energy = 0.0;
  for (size_t k = 0; k < newPositions.size(); ++k) {
    if (inverseMasses[k] <= 0.0) continue; // pinned: no mass to speak of, and driven from outside
    double mass = 1.0 / inverseMasses[k];
    glm::dvec3 velocity = (newPositions[k] - oldPositions[k]) / dtSeconds;
    energy += 0.5 * mass * glm::dot(velocity, velocity) - mass * glm::dot(gravity, newPositions[k]);
  }
  return energy;
}

void addEnergy(EnergyRatioAccumulator& accumulator, double energy) {
  if (std::isnan(accumulator.initialEnergy)) {
    accumulator.initialEnergy = energy;
    return;
  }
  accumulator.latestRatio = energy / accumulator.initialEnergy;
  accumulator.maxDeviation = std::max(accumulator.maxDeviation, std::abs(accumulator.latestRatio - 1.0));
}

double periodFromCrossings(std::span<const double> samples, double sampleSeconds, double level) {
  double first = 0.0, last = 0.0;
  int crossings = 0;
  for (size_t k = 1; k < samples.size(); ++k) {
    double before = samples[k - 1] - level, after = samples[k] - level;
    if (!(before < 0.0 && after >= 0.0)) continue;
    double time = (double(k - 1) + before / (before - after)) * sampleSeconds;
    if (crossings == 0) first = time;
    last = time;
    crossings += 1;
  }
  return crossings < 2 ? std::numeric_limits<double>::quiet_NaN() : (last - first) / double(crossings - 1);
}

double simplePendulumPeriod(double lengthMeters, double gravity, double amplitudeRadians) {
  return 4.0 * std::sqrt(lengthMeters / gravity) * std::comp_ellint_1(std::sin(0.5 * amplitudeRadians));
}

Penetration measurePenetration(std::span<const glm::dvec3> positions, std::span<const SphereCollider> spheres,
                               std::span<const double> inverseMasses) {
  Penetration penetration;
  for (size_t k = 0; k < positions.size(); ++k) {
    if (!inverseMasses.empty() && inverseMasses[k] == 0.0) continue;
    double deepest = 0.0;
    for (const SphereCollider& sphere : spheres)
      deepest = std::max(deepest, sphere.radiusMeters - glm::length(positions[k] - sphere.centre));
    if (deepest > 0.0) {
      penetration.count += 1;
      penetration.maxDepthMeters = std::max(penetration.maxDepthMeters, deepest);
    }
  }
  return penetration;
}

uint64_t countNonFinite(std::span<const glm::dvec3> positions) {
  return uint64_t(std::count_if(positions.begin(), positions.end(), [](glm::dvec3 p) { return !isFinite(p); }));
}

double maxRealizedSpeed(std::span<const glm::dvec3> oldPositions, std::span<const glm::dvec3> newPositions,
                        double dtSeconds) {
  double fastest = 0.0;
  for (size_t k = 0; k < newPositions.size(); ++k)
    if (isFinite(oldPositions[k]) && isFinite(newPositions[k]))
      fastest = std::max(fastest, glm::length(newPositions[k] - oldPositions[k]) / dtSeconds);
  return fastest;
}

} // namespace hair
