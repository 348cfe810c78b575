// XPBD with alpha = 0 and one iteration: with no compliance the multiplier update reduces to
// dLambda = -C / (w_a + w_b), and with a single iteration the accumulated multiplier is never read
// again, so none is stored. The root is treated as infinitely heavy (w = 0) inside the constraint
// solve however the caller set its inverse mass, since it is driven, not simulated.
#include "xpbd_reference.h"

#include <stdexcept>

namespace hair {
namespace {

// One substep of length h ending at time `endTime`.
void xpbdSubstep(ChainState& state, std::vector<glm::dvec3>& previous, const std::vector<double>& restLengths,
                 const std::vector<double>& inverseMasses, glm::dvec3 gravity, double h, double endTime,
                 const std::function<glm::dvec3(double)>& rootAt) {
  size_t n = state.positions.size();
  previous = state.positions;
  state.positions[0] = rootAt(endTime);
  for (size_t i = 1; i < n; ++i) {
    if (inverseMasses[i] == 0.0) continue;
    state.velocities[i] += h * gravity;
    state.positions[i] += h * state.velocities[i];
  }
  for (size_t i = 1; i < n; ++i) {
    double wa = i == 1 ? 0.0 : inverseMasses[i - 1];
    double wb = inverseMasses[i];
    if (wa + wb == 0.0) continue;
    glm::dvec3 delta = state.positions[i] - state.positions[i - 1];
    double distance = glm::length(delta);
    // Coincident particles have no constraint direction; skip rather than divide by zero.
    if (!(distance > 1e-300)) continue;
    glm::dvec3 direction = delta / distance;
    double deltaLambda = -(distance - restLengths[i - 1]) / (wa + wb);
    state.positions[i - 1] -= wa * deltaLambda * direction;
    state.positions[i] += wb * deltaLambda * direction;
  }
  for (size_t i = 0; i < n; ++i)
    state.velocities[i] = (state.positions[i] - previous[i]) / h;
}

} // namespace

void xpbdChainAdvance(ChainState& state, const std::vector<double>& restLengths,
                      const std::vector<double>& inverseMasses, glm::dvec3 gravity, double startTime, double seconds,
                      uint64_t substeps, const std::function<glm::dvec3(double)>& rootAt) {
  size_t n = state.positions.size();
  if (n == 0 || state.velocities.size() != n || inverseMasses.size() != n || restLengths.size() + 1 != n)
    throw std::invalid_argument("xpbdChainAdvance: need n positions, velocities and inverse masses, n - 1 lengths");
  if (substeps == 0) throw std::invalid_argument("xpbdChainAdvance: substeps must be positive");
  double h = seconds / double(substeps);
  std::vector<glm::dvec3> previous;
  for (uint64_t k = 1; k <= substeps; ++k) {
    // Time from the substep index, not a running sum, so long runs do not drift off the root's clock.
    double endTime = startTime + seconds * (double(k) / double(substeps));
    xpbdSubstep(state, previous, restLengths, inverseMasses, gravity, h, endTime, rootAt);
  }
}

} // namespace hair
