// CPU tests of the reference solvers and the error metrics (docs/NUMERICS.md): the N-link pendulum
// ODE against conservation of energy, the exact simple-pendulum period and the analytic 2-link
// normal modes; the small-step XPBD chain against the ODE, with its first-order convergence; and
// every metric on hand-made data whose answer is known. Each tolerance is stated with the figure
// measured when it was set (Release build, x86-64, GCC).
#include "hair/metrics.h"
#include "hair/pendulum_ode.h"
#include "hair/xpbd_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <utility>

namespace {

using glm::dvec3;

std::vector<double> sampleTimes(double seconds, double interval) {
  std::vector<double> times;
  for (uint64_t k = 0; double(k) * interval <= seconds * (1.0 + 1e-12); ++k)
    times.push_back(double(k) * interval);
  return times;
}

// Per-particle rest lengths in the StrandSet convention the metrics use (0 at the root).
std::vector<double> perParticleLengths(const hair::PlanarChain& chain) {
  std::vector<double> lengths = {0.0};
  lengths.insert(lengths.end(), chain.lengths.begin(), chain.lengths.end());
  return lengths;
}

// The largest |E(t)/E(0) - 1| over the run.
double energyDrift(const hair::PlanarChain& chain, const std::vector<double>& theta0, double seconds) {
  std::vector<double> rest(theta0.size(), 0.0);
  auto samples = hair::integratePlanarChain(chain, theta0, rest, sampleTimes(seconds, 0.01));
  hair::EnergyRatioAccumulator energy;
  for (const hair::PlanarChainSample& sample : samples)
    hair::addEnergy(energy, hair::chainEnergy(chain, sample.angles, sample.rates));
  return energy.maxDeviation;
}

const hair::PlanarChain threeLinks = {{0.10, 0.08, 0.06}, {1.0, 0.7, 0.5}};
const hair::PlanarChain fiveLinks = {{0.06, 0.05, 0.05, 0.04, 0.04}, {1.0, 0.8, 0.6, 0.5, 0.3}};
const std::vector<double> threeAngles = {1.2, -0.6, 2.0};
const std::vector<double> fiveAngles = {0.9, 1.5, -0.4, 0.7, 2.2};

// Energy is conserved by the equations; what drifts is the integrator's error (tolerance 1e-12).
// Both chains are wildly chaotic at these angles, which is the hard case for step control.
// Tolerance 1e-9; measured 4.6e-12 (3 links) and 5.1e-12 (5 links).
TEST(PendulumOde, ConservesEnergyOfThreeAndFiveLinkChains) {
  double drift3 = energyDrift(threeLinks, threeAngles, 2.0);
  double drift5 = energyDrift(fiveLinks, fiveAngles, 2.0);
  std::printf("energy drift over 2 s: 3 links %.3g, 5 links %.3g\n", drift3, drift5);
  EXPECT_LT(drift3, 1e-9);
  EXPECT_LT(drift5, 1e-9);
}

double oneLinkPeriod(double length, double amplitude) {
  hair::PlanarChain chain = {{length}, {1.0}};
  const double interval = 1e-3;
  std::vector<double> tipX;
  for (const auto& frame : hair::solvePlanarChain(chain, {amplitude}, sampleTimes(6.0, interval)))
    tipX.push_back(frame.back().x);
  return hair::periodFromCrossings(tipX, interval);
}

// Period from the tip's upward zero crossings over 6 s sampled at 1 kHz. Tolerance 1e-6 relative;
// measured 2.2e-10 at 30 degrees and -9.0e-10 at 90 degrees.
TEST(PendulumOde, OneLinkMatchesTheExactPendulumPeriodAt30And90Degrees) {
  const double length = 0.2;
  for (double degrees : {30.0, 90.0}) {
    double amplitude = degrees * std::numbers::pi / 180.0;
    double exact = hair::simplePendulumPeriod(length, 9.81, amplitude);
    double measured = oneLinkPeriod(length, amplitude);
    std::printf("1-link period at %g deg: exact %.9f s, ODE %.9f s, relative error %.3g\n", degrees, exact, measured,
                measured / exact - 1.0);
    EXPECT_NEAR(measured / exact, 1.0, 1e-6) << degrees << " degrees";
  }
}

// Linearized, two equal links (length l, mass m) have M = m l^2 [[2, 1], [1, 1]] and K = m g l diag(2, 1);
// det(K - w^2 M) = 0 gives (w^2 l/g)^2 - 4 (w^2 l/g) + 2 = 0, so w^2 = (g/l)(2 -+ sqrt 2), with mode
// shapes theta2/theta1 = +sqrt 2 (slow) and -sqrt 2 (fast). What remains at theta1 = 1 mrad is the
// nonlinear frequency shift, quadratic in the amplitude (halving it quarters the error; the sampling
// interval does not matter): measured -7.9e-8 (slow) and -1.85e-6 (fast), tolerance 1e-4.
double normalModeFrequency(double shape) {
  const double length = 0.1, amplitude = 1e-3, interval = 1e-3;
  hair::PlanarChain chain = {{length, length}, {1.0, 1.0}};
  std::vector<double> firstX;
  for (const auto& frame : hair::solvePlanarChain(chain, {amplitude, shape * amplitude}, sampleTimes(4.0, interval)))
    firstX.push_back(frame[1].x);
  return 2.0 * std::numbers::pi / hair::periodFromCrossings(firstX, interval);
}

TEST(PendulumOde, TwoLinkNormalModesOscillateAtTheAnalyticFrequencies) {
  const double g = 9.81, l = 0.1;
  double slowExact = std::sqrt(g / l * (2.0 - std::sqrt(2.0)));
  double fastExact = std::sqrt(g / l * (2.0 + std::sqrt(2.0)));
  double slow = normalModeFrequency(std::sqrt(2.0));
  double fast = normalModeFrequency(-std::sqrt(2.0));
  std::printf("normal modes: slow %.7f rad/s (exact %.7f, rel %.3g), fast %.7f rad/s (exact %.7f, rel %.3g)\n", slow,
              slowExact, slow / slowExact - 1.0, fast, fastExact, fast / fastExact - 1.0);
  EXPECT_NEAR(slow / slowExact, 1.0, 1e-4);
  EXPECT_NEAR(fast / fastExact, 1.0, 1e-4);
}

TEST(PendulumOde, PositionsStartAtTheRootAndKeepLinkLengths) {
  auto frames = hair::solvePlanarChain(threeLinks, threeAngles, {0.0, 0.3});
  ASSERT_EQ(frames.size(), 2u);
  for (const auto& frame : frames) {
    ASSERT_EQ(frame.size(), 4u);
    EXPECT_EQ(frame[0], dvec3(0.0));
    for (size_t i = 1; i < frame.size(); ++i)
      EXPECT_NEAR(glm::length(frame[i] - frame[i - 1]), threeLinks.lengths[i - 1], 1e-15);
  }
  EXPECT_NEAR(frames[0][1].x, 0.1 * std::sin(1.2), 1e-16);
  EXPECT_NEAR(frames[0][1].y, -0.1 * std::cos(1.2), 1e-16);
  // Times need not start at 0: the integration still starts there.
  auto later = hair::solvePlanarChain(threeLinks, threeAngles, {0.3});
  ASSERT_EQ(later.size(), 1u);
  EXPECT_NEAR(glm::length(later[0][3] - frames[1][3]), 0.0, 1e-10);
  EXPECT_THROW(hair::solvePlanarChain(threeLinks, {0.1}, {0.0}), std::invalid_argument);
  EXPECT_THROW(hair::solvePlanarChain(threeLinks, threeAngles, {0.2, 0.1}), std::invalid_argument);
}

// XPBD vs the ODE over 0.5 s, sampled every 10 ms, from the same state at rest.
struct CrossCheck {
  double positionError;    // E_pos
  double tipErrorRelative; // at 0.5 s
  double maxStretch;
};

CrossCheck xpbdAgainstOde(const hair::PlanarChain& chain, const std::vector<double>& theta0,
                          uint64_t substepsPerSecond) {
  const double frameSeconds = 0.01, seconds = 0.5;
  std::vector<double> times = sampleTimes(seconds, frameSeconds);
  auto reference = hair::solvePlanarChain(chain, theta0, times);
  hair::ChainState state = {reference[0], std::vector<dvec3>(reference[0].size(), dvec3(0.0))};
  std::vector<double> inverseMasses = {0.0};
  for (double mass : chain.masses)
    inverseMasses.push_back(1.0 / mass);
  std::vector<double> restLengths = perParticleLengths(chain);
  std::vector<hair::StrandRange> strand = {{0, uint32_t(state.positions.size())}};
  hair::TrajectoryErrorAccumulator error;
  hair::StretchAccumulator stretch;
  auto fixedRoot = [](double) { return dvec3(0.0); };
  for (size_t frame = 1; frame < times.size(); ++frame) {
    hair::xpbdChainAdvance(state, chain.lengths, inverseMasses, dvec3(0.0, -chain.gravity, 0.0), times[frame - 1],
                           frameSeconds, uint64_t(double(substepsPerSecond) * frameSeconds), fixedRoot);
    hair::addTrajectoryFrame(error, state.positions, reference[frame], restLengths, strand);
    hair::addStretchFrame(stretch, state.positions, restLengths, strand);
  }
  return {hair::positionError(error), error.lastTipErrorRelative, stretch.maxAbsStretch};
}

// A bent chain released from rest (about 45 degrees at the root, straightening toward the tip), with
// unequal links and masses so the mass coupling mu_ij is exercised. XPBD's error is first order:
// doubling the substeps halves E_pos (ratios measured 1.98 to 2.00), checked out to 1e6 substeps/s.
const std::vector<double> threeBent = {0.8, 0.5, 0.3};
const std::vector<double> fiveBent = {0.8, 0.6, 0.5, 0.4, 0.3};

void expectFirstOrderConvergence(const char* name, const hair::PlanarChain& chain, const std::vector<double>& theta0,
                                 double boundAt1e4, double boundAt1e5) {
  CrossCheck coarse = xpbdAgainstOde(chain, theta0, 10000);
  CrossCheck fine = xpbdAgainstOde(chain, theta0, 20000);
  CrossCheck finer = xpbdAgainstOde(chain, theta0, 40000);
  CrossCheck finest = xpbdAgainstOde(chain, theta0, 100000);
  std::printf("%s XPBD vs ODE over 0.5 s, E_pos (tip error/L, max stretch) at substeps/s:\n", name);
  const std::pair<const char*, CrossCheck> results[] = {
      {"1e4", coarse}, {"2e4", fine}, {"4e4", finer}, {"1e5", finest}};
  for (auto [rate, result] : results)
    std::printf("  %s: %.3g (%.3g, %.3g)\n", rate, result.positionError, result.tipErrorRelative, result.maxStretch);
  std::printf("  ratios 1e4/2e4 %.3f, 2e4/4e4 %.3f\n", coarse.positionError / fine.positionError,
              fine.positionError / finer.positionError);
  EXPECT_LT(coarse.positionError, boundAt1e4);
  EXPECT_LT(finest.positionError, boundAt1e5);
  // First order: doubling the substeps halves the error (ratio 2); demand at least 1.8.
  EXPECT_GT(coarse.positionError / fine.positionError, 1.8);
  EXPECT_GT(fine.positionError / finer.positionError, 1.8);
}

// Measured E_pos 1.24e-3 at 1e4 substeps/s and 1.25e-4 at 1e5; bounds 2e-3 and 2e-4.
TEST(XpbdReference, ConvergesToTheOdeOnAPlanarThreeLinkChain) {
  expectFirstOrderConvergence("3-link", threeLinks, threeBent, 2e-3, 2e-4);
}

// Measured E_pos 2.39e-3 at 1e4 substeps/s and 2.44e-4 at 1e5; bounds 4e-3 and 4e-4.
TEST(XpbdReference, ConvergesToTheOdeOnAPlanarFiveLinkChain) {
  expectFirstOrderConvergence("5-link", fiveLinks, fiveBent, 4e-3, 4e-4);
}

// A root moving at constant velocity, with the chain sharing that velocity, is the fixed-root motion
// seen from a moving frame (Galilean invariance): this checks the root is driven on the right clock.
TEST(XpbdReference, UniformlyMovingRootGivesTheFixedRootMotionShifted) {
  const dvec3 drift = {0.3, 0.1, -0.2};
  hair::ChainState still = {{dvec3(0.0), dvec3(0.05, -0.05, 0.0), dvec3(0.1, -0.05, 0.02)},
                            std::vector<dvec3>(3, dvec3(0.0))};
  const std::vector<double> lengths = {std::sqrt(0.005), std::sqrt(0.0029)}, inverseMasses = {0.0, 1.0, 2.0};
  hair::ChainState moving = still;
  for (dvec3& velocity : moving.velocities)
    velocity = drift;
  const dvec3 gravity = {0.0, -9.81, 0.0};
  hair::xpbdChainAdvance(still, lengths, inverseMasses, gravity, 0.0, 0.25, 2500, [](double) { return dvec3(0.0); });
  hair::xpbdChainAdvance(moving, lengths, inverseMasses, gravity, 0.0, 0.25, 2500, [&](double t) { return drift * t; });
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(glm::length(moving.positions[i] - (still.positions[i] + 0.25 * drift)), 0.0, 1e-12) << i;
    EXPECT_NEAR(glm::length(moving.velocities[i] - (still.velocities[i] + drift)), 0.0, 1e-9) << i;
  }
  EXPECT_THROW(hair::xpbdChainAdvance(still, {0.1}, inverseMasses, gravity, 0.0, 0.1, 10, nullptr),
               std::invalid_argument);
}

// Two segments of rest length 1: the first stretched by 10%, the second exact.
TEST(Metrics, StretchOfAHandMadeStrand) {
  std::vector<dvec3> positions = {dvec3(0.0), dvec3(1.1, 0.0, 0.0), dvec3(1.1, -1.0, 0.0)};
  std::vector<double> restLengths = {0.0, 1.0, 1.0};
  std::vector<hair::StrandRange> strand = {{0, 3}};
  hair::StretchAccumulator stretch;
  hair::addStretchFrame(stretch, positions, restLengths, strand);
  EXPECT_NEAR(stretch.maxAbsStretch, 0.1, 1e-15);
  EXPECT_NEAR(hair::rmsStretch(stretch), std::sqrt(0.01 / 2.0), 1e-15);
  EXPECT_NEAR(stretch.maxTotalLengthError, 0.05, 1e-15);
  // A second, compressed frame: 2 more segments, e = -0.2 and 0.
  positions[1].x = 0.8;
  positions[2].x = 0.8;
  hair::addStretchFrame(stretch, positions, restLengths, strand);
  EXPECT_EQ(stretch.segments, 4u);
  EXPECT_NEAR(stretch.maxAbsStretch, 0.2, 1e-15);
  EXPECT_NEAR(hair::rmsStretch(stretch), std::sqrt((0.01 + 0.04) / 4.0), 1e-15);
  EXPECT_NEAR(stretch.maxTotalLengthError, 0.1, 1e-15);
}

// Two strands of length 0.5 and 1: every non-root particle off by 5 mm; then a frame with the tip of
// the second strand alone off by 2 cm.
TEST(Metrics, TrajectoryErrorOfAKnownOffset) {
  std::vector<dvec3> reference = {dvec3(0.0), dvec3(0, -0.5, 0), dvec3(1, 0, 0), dvec3(1, -0.5, 0), dvec3(1, -1, 0)};
  std::vector<double> restLengths = {0.0, 0.5, 0.0, 0.5, 0.5};
  std::vector<hair::StrandRange> strands = {{0, 2}, {2, 3}};
  std::vector<dvec3> positions = reference;
  for (size_t k : {1, 3, 4})
    positions[k] += dvec3(0.003, 0.004, 0.0);
  positions[0] += dvec3(1.0); // a root is prescribed: never counted
  hair::TrajectoryErrorAccumulator error;
  hair::addTrajectoryFrame(error, positions, reference, restLengths, strands);
  double expected = std::sqrt((0.005 * 0.005 / 0.25 + 2 * 0.005 * 0.005) / 3.0);
  EXPECT_NEAR(hair::positionError(error), expected, 1e-15);
  EXPECT_NEAR(error.lastTipErrorMeters, 0.005, 1e-15);
  EXPECT_NEAR(error.lastTipErrorRelative, 0.01, 1e-15); // 5 mm of the 0.5 m strand

  positions = reference;
  positions[4] += dvec3(0.0, 0.0, 0.02);
  hair::addTrajectoryFrame(error, positions, reference, restLengths, strands);
  EXPECT_EQ(error.samples, 6u);
  EXPECT_NEAR(hair::positionError(error), std::sqrt((3.0 * expected * expected + 0.02 * 0.02) / 6.0), 1e-15);
  EXPECT_NEAR(error.lastTipErrorMeters, 0.02, 1e-15);
  EXPECT_NEAR(error.lastTipErrorRelative, 0.02, 1e-15);
}

// A particle of mass 2 falling from rest at height h, x(t) = h - g t^2/2, sampled exactly. The
// realized velocity is the mid-step velocity -g (t - dt/2), so E = m (g h - g^2 dt (t - dt/4) / 2),
// not m g h: the metric's own first-order bias, which vanishes with dt. A pinned particle adds nothing.
TEST(Metrics, EnergyOfAFallingParticle) {
  const double g = 9.81, h = 2.0, dt = 0.01, mass = 2.0;
  auto height = [&](double t) { return h - 0.5 * g * t * t; };
  std::vector<double> inverseMasses = {0.0, 1.0 / mass};
  hair::EnergyRatioAccumulator ratio;
  for (int step = 1; step <= 50; ++step) {
    double t = step * dt;
    std::vector<dvec3> before = {dvec3(5.0), dvec3(0.0, height(t - dt), 0.0)};
    std::vector<dvec3> after = {dvec3(-5.0), dvec3(0.0, height(t), 0.0)};
    double energy = hair::realizedEnergy(before, after, inverseMasses, dvec3(0.0, -g, 0.0), dt);
    EXPECT_NEAR(energy, mass * (g * h - 0.5 * g * g * dt * (t - 0.25 * dt)), 1e-12) << t;
    hair::addEnergy(ratio, energy);
  }
  double first = g * h - 0.5 * g * g * dt * 0.75 * dt, last = g * h - 0.5 * g * g * dt * (0.5 - 0.25 * dt);
  EXPECT_NEAR(ratio.latestRatio, last / first, 1e-13);
  EXPECT_NEAR(ratio.maxDeviation, 1.0 - last / first, 1e-13);
}

TEST(Metrics, PendulumPeriods) {
  // K(sin 45 deg) = 1.8540746773013719 (tables); small amplitudes give 2 pi sqrt(L/g).
  EXPECT_NEAR(hair::simplePendulumPeriod(1.0, 9.81, std::numbers::pi / 2.0),
              4.0 * std::sqrt(1.0 / 9.81) * 1.8540746773013719, 1e-14);
  EXPECT_NEAR(hair::simplePendulumPeriod(0.3, 9.81, 1e-6), 2.0 * std::numbers::pi * std::sqrt(0.3 / 9.81), 1e-12);
  // A cosine of period 0.37 s sampled at 1 kHz: crossings interpolate to ~1e-9 s here.
  std::vector<double> samples;
  for (int k = 0; k < 3000; ++k)
    samples.push_back(0.1 * std::cos(2.0 * std::numbers::pi * k * 1e-3 / 0.37) + 0.5);
  EXPECT_NEAR(hair::periodFromCrossings(samples, 1e-3, 0.5), 0.37, 1e-8);
  EXPECT_TRUE(std::isnan(hair::periodFromCrossings(samples, 1e-3, 0.0))); // never crosses 0
}

TEST(Metrics, PenetrationAtKnownDepths) {
  std::vector<hair::SphereCollider> spheres = {{dvec3(0.0), 0.1}, {dvec3(1.0, 0.0, 0.0), 0.2}};
  std::vector<dvec3> positions = {
      dvec3(0.0, 0.05, 0.0),  // pinned root, 5 cm deep: skipped
      dvec3(0.0, 0.07, 0.0),  // 3 cm deep in the first
      dvec3(0.0, 0.0, 0.099), // 1 mm deep
      dvec3(0.0, 0.2, 0.0),   // outside both
      dvec3(0.96, 0.0, 0.0),  // 16 cm deep in the second
      dvec3(0.0, 0.1, 0.0),   // on the surface: not inside
  };
  std::vector<double> inverseMasses = {0.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  hair::Penetration skipPinned = hair::measurePenetration(positions, spheres, inverseMasses);
  EXPECT_EQ(skipPinned.count, 3u);
  EXPECT_NEAR(skipPinned.maxDepthMeters, 0.16, 1e-15);
  positions[4] = dvec3(2.0); // without the deep one; and counting the root
  hair::Penetration all = hair::measurePenetration(positions, spheres);
  EXPECT_EQ(all.count, 3u);
  EXPECT_NEAR(all.maxDepthMeters, 0.05, 1e-15);
}

TEST(Metrics, CountsNonFiniteParticlesAndMaxSpeed) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<dvec3> before = {dvec3(0.0), dvec3(1.0), dvec3(2.0), dvec3(3.0), dvec3(4.0)};
  std::vector<dvec3> after = {dvec3(0.0, 0.3, 0.4), dvec3(nan, 1.0, 1.0), dvec3(2.0, inf, 2.0), dvec3(3.0, 3.0, -inf),
                              dvec3(4.0, 4.1, 4.0)};
  EXPECT_EQ(hair::countNonFinite(before), 0u);
  EXPECT_EQ(hair::countNonFinite(after), 3u);
  EXPECT_NEAR(hair::maxRealizedSpeed(before, after, 0.1), 5.0, 1e-12); // |(0, 0.3, 0.4)| / 0.1
}

TEST(Metrics, StrandRangesAndParticleArraysFromTheGpuLayout) {
  std::vector<gpu::Strand> strands(2);
  strands[0].firstParticle = 0, strands[0].particleCount = 3;
  strands[1].firstParticle = 3, strands[1].particleCount = 5;
  std::vector<hair::StrandRange> ranges = hair::strandRanges(strands);
  ASSERT_EQ(ranges.size(), 2u);
  EXPECT_EQ(ranges[1].first, 3u);
  EXPECT_EQ(ranges[1].count, 5u);
  std::vector<glm::vec4> particles = {glm::vec4(1, 2, 3, 0), glm::vec4(4, 5, 6, 0.5f)};
  hair::ParticleArrays arrays = hair::splitParticles(particles);
  EXPECT_EQ(arrays.positions[1], dvec3(4, 5, 6));
  EXPECT_EQ(arrays.inverseMasses, (std::vector<double>{0.0, 0.5}));
}

} // namespace
