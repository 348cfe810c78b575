// The N-link pendulum ODE. Each evaluation builds the mass matrix M_ij = l_i l_j mu_ij cos(th_i - th_j)
// (symmetric positive definite for any configuration, so the solve never meets a singular matrix)
// and solves M th'' = b by Gaussian elimination with partial pivoting; n is a few dozen at most, so
// a dense O(n^3) solve per evaluation costs nothing next to the accuracy it buys.
#include "pendulum_ode.h"

#include <boost/numeric/odeint.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace hair {
namespace {

using OdeState = std::vector<double>; // angles (n) then rates (n)

// Solves matrix * x = rhs in place (rhs becomes x); matrix is n*n, row-major, and is destroyed.
void solveDense(std::vector<double>& matrix, std::vector<double>& rhs, size_t n) {
  for (size_t column = 0; column < n; ++column) {
    size_t pivot = column;
    for (size_t row = column + 1; row < n; ++row)
      if (std::abs(matrix[row * n + column]) > std::abs(matrix[pivot * n + column])) pivot = row;
    if (pivot != column) {
      for (size_t k = 0; k < n; ++k)
        std::swap(matrix[column * n + k], matrix[pivot * n + k]);
      std::swap(rhs[column], rhs[pivot]);
    }
    double diagonal = matrix[column * n + column];
    for (size_t row = column + 1; row < n; ++row) {
      double factor = matrix[row * n + column] / diagonal;
      if (factor == 0.0) continue;
      for (size_t k = column; k < n; ++k)
        matrix[row * n + k] -= factor * matrix[column * n + k];
      rhs[row] -= factor * rhs[column];
    }
  }
  for (size_t row = n; row-- > 0;) {
    double sum = rhs[row];
    for (size_t k = row + 1; k < n; ++k)
      sum -= matrix[row * n + k] * rhs[k];
    rhs[row] = sum / matrix[row * n + row];
  }
}

// The equations of motion, with the mass suffix sums mu_k = sum_{j >= k} m_j computed once.
struct ChainDynamics {
  const PlanarChain& chain;
  std::vector<double> suffixMass;

  explicit ChainDynamics(const PlanarChain& c) : chain(c), suffixMass(c.masses.size() + 1, 0.0) {
    for (size_t k = c.masses.size(); k-- > 0;)
      suffixMass[k] = suffixMass[k + 1] + c.masses[k];
  }

  void operator()(const OdeState& x, OdeState& dxdt, double /*t*/) const {
    size_t n = chain.lengths.size();
    const double* angle = x.data();
    const double* rate = x.data() + n;
    std::vector<double> matrix(n * n), accel(n);
    for (size_t i = 0; i < n; ++i) {
      double li = chain.lengths[i];
      double rhs = -chain.gravity * li * suffixMass[i] * std::sin(angle[i]);
      for (size_t j = 0; j < n; ++j) {
        double coupling = li * chain.lengths[j] * suffixMass[std::max(i, j)];
        double difference = angle[i] - angle[j];
        matrix[i * n + j] = coupling * std::cos(difference);
        rhs -= coupling * std::sin(difference) * rate[j] * rate[j];
      }
      accel[i] = rhs;
    }
    solveDense(matrix, accel, n);
    for (size_t i = 0; i < n; ++i) {
      dxdt[i] = rate[i];
      dxdt[n + i] = accel[i];
    }
  }
};

void validate(const PlanarChain& chain, const std::vector<double>& theta0, const std::vector<double>& omega0,
              const std::vector<double>& times) {
  size_t n = chain.lengths.size();
  if (n == 0 || chain.masses.size() != n) throw std::invalid_argument("planar chain: need one mass per link");
  if (theta0.size() != n || omega0.size() != n)
    throw std::invalid_argument("planar chain: need one initial angle and rate per link");
  for (size_t i = 0; i < n; ++i)
    if (!(chain.lengths[i] > 0.0) || !(chain.masses[i] > 0.0))
      throw std::invalid_argument("planar chain: lengths and masses must be positive");
  for (size_t k = 0; k < times.size(); ++k)
    if (!(times[k] >= 0.0) || (k > 0 && !(times[k] > times[k - 1])))
      throw std::invalid_argument("planar chain: times must be >= 0 and strictly increasing");
}

} // namespace

std::vector<PlanarChainSample> integratePlanarChain(const PlanarChain& chain, const std::vector<double>& theta0,
                                                    const std::vector<double>& omega0,
                                                    const std::vector<double>& times) {
  validate(chain, theta0, omega0, times);
  std::vector<PlanarChainSample> samples;
  if (times.empty()) return samples;
  size_t n = chain.lengths.size();
  OdeState x(theta0);
  x.insert(x.end(), omega0.begin(), omega0.end());

  // integrate_times observes its first time point; start it at t = 0 and drop that sample when the
  // caller did not ask for it.
  std::vector<double> observed;
  bool startAdded = times.front() > 0.0;
  if (startAdded) observed.push_back(0.0);
  observed.insert(observed.end(), times.begin(), times.end());

  namespace odeint = boost::numeric::odeint;
  auto stepper = odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_fehlberg78<OdeState>());
  size_t toSkip = startAdded ? 1 : 0;
  auto observer = [&](const OdeState& state, double t) {
    if (toSkip > 0) {
      --toSkip;
      return;
    }
    samples.push_back({t, OdeState(state.begin(), state.begin() + n), OdeState(state.begin() + n, state.end())});
  };
  odeint::integrate_times(stepper, ChainDynamics(chain), x, observed.begin(), observed.end(), 1e-4, observer);
  return samples;
}

std::vector<glm::dvec3> chainPositions(const PlanarChain& chain, const std::vector<double>& angles) {
  std::vector<glm::dvec3> positions(1, glm::dvec3(0.0));
  glm::dvec3 tip(0.0);
  for (size_t i = 0; i < chain.lengths.size(); ++i) {
    tip += chain.lengths[i] * glm::dvec3(std::sin(angles[i]), -std::cos(angles[i]), 0.0);
    positions.push_back(tip);
  }
  return positions;
}

std::vector<std::vector<glm::dvec3>> solvePlanarChain(const PlanarChain& chain, const std::vector<double>& theta0,
                                                      const std::vector<double>& times) {
  std::vector<double> rest(theta0.size(), 0.0);
  std::vector<std::vector<glm::dvec3>> frames;
  for (const PlanarChainSample& sample : integratePlanarChain(chain, theta0, rest, times))
    frames.push_back(chainPositions(chain, sample.angles));
  return frames;
}

double chainEnergy(const PlanarChain& chain, const std::vector<double>& angles, const std::vector<double>& rates) {
  glm::dvec2 position(0.0), velocity(0.0);
  double energy = 0.0;
  for (size_t i = 0; i < chain.lengths.size(); ++i) {
    double l = chain.lengths[i];
    position += l * glm::dvec2(std::sin(angles[i]), -std::cos(angles[i]));
    velocity += l * rates[i] * glm::dvec2(std::cos(angles[i]), std::sin(angles[i]));
    energy += chain.masses[i] * (0.5 * glm::dot(velocity, velocity) + chain.gravity * position.y);
  }
  return energy;
}

} // namespace hair
