// A small-step XPBD chain in double precision: the reference for 3D cases the planar angle ODE
// (pendulum_ode.h) cannot express, such as a root that moves. Compliance 0 (inextensible links),
// one Gauss–Seidel sweep root to tip per substep, and many substeps (Macklin et al. 2019, "Small
// Steps in Physics Simulation"): its error is first order in the substep, so with 1e4 or more
// substeps per simulated second it tracks the exact constrained motion closely (the tests measure
// how closely against the ODE on planar chains).
#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace hair {

// One chain, root first. Velocities are the realized ones, (x_new - x_old)/h of the last substep.
struct ChainState {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> velocities;
};

// Advances `state` by `seconds` in `substeps` equal XPBD substeps (alpha = 0, one iteration each).
// restLengths has one entry per segment (n - 1): segment i joins particle i and i + 1. Particle 0
// is the root: whatever its inverse mass, it is placed at rootAt(t) at the end of each substep
// (t = startTime + k * seconds / substeps, k = 1..substeps). Any other particle with inverse mass 0
// stays where it is. Throws std::invalid_argument on mismatched sizes or zero substeps.
void xpbdChainAdvance(ChainState& state, const std::vector<double>& restLengths,
                      const std::vector<double>& inverseMasses, glm::dvec3 gravity, double startTime, double seconds,
                      uint64_t substeps, const std::function<glm::dvec3(double)>& rootAt);

} // namespace hair
