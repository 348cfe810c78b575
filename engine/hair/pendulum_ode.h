// The exact reference for an inextensible strand: a planar chain of point masses on massless rigid
// links with a fixed root is an N-link pendulum, and in reduced (angle) coordinates its motion is
// an ODE with no constraint to drift. An adaptive 8th-order Runge–Kutta–Fehlberg integrator
// (Boost.Odeint) solves it in double precision to about 1e-12, far below any solver error we
// measure, so simulated strands can be compared with it particle by particle (docs/NUMERICS.md).
#pragma once
#include <glm/glm.hpp>

#include <vector>

namespace hair {

// Link i joins particle i-1 to particle i (particle 0 is the fixed root at the origin); masses[i]
// is the mass of the particle at the free end of link i. Both vectors have one entry per link.
struct PlanarChain {
  std::vector<double> lengths; // metres, > 0
  std::vector<double> masses;  // kg, > 0
  double gravity = 9.81;       // m/s^2, along -y
};

// The chain at one instant: angles from the downward vertical (radians, positive toward +x) and
// their rates (rad/s), one per link.
struct PlanarChainSample {
  double timeSeconds = 0.0;
  std::vector<double> angles;
  std::vector<double> rates;
};

// Integrates from t = 0 (angles theta0, rates omega0) and returns the state at each of `times`
// (seconds, >= 0, strictly increasing). Throws std::invalid_argument on inconsistent input.
std::vector<PlanarChainSample> integratePlanarChain(const PlanarChain& chain, const std::vector<double>& theta0,
                                                    const std::vector<double>& omega0,
                                                    const std::vector<double>& times);

// Particle positions, root first (at the origin; x right, y up, z = 0), for the given angles.
std::vector<glm::dvec3> chainPositions(const PlanarChain& chain, const std::vector<double>& angles);

// Particle positions at each requested time, released from rest at theta0.
std::vector<std::vector<glm::dvec3>> solvePlanarChain(const PlanarChain& chain, const std::vector<double>& theta0,
                                                      const std::vector<double>& times);

// Kinetic plus potential energy (joules; potential zero at the root's height).
double chainEnergy(const PlanarChain& chain, const std::vector<double>& angles, const std::vector<double>& rates);

} // namespace hair
