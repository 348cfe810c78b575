// The solvers in double precision. Keep in step with shaders/simulate.comp.glsl and the files it
// includes: same order of operations, same collision projections, same fallbacks and guards.
#include "reference.h"

#include <algorithm>
#include <cmath>
#include <thread>

namespace hair {
namespace {

using glm::dvec3;

struct Sphere {
  dvec3 centre;
  double radius;
};

struct Step {
  const StepInput& input;
  std::vector<Sphere> spheres; // in simulation space at the end of the step
};

dvec3 safeNormalize(dvec3 v, dvec3 fallback) {
  double lengthSquared = glm::dot(v, v);
  return lengthSquared > 1e-24 ? v / std::sqrt(lengthSquared) : fallback;
}

dvec3 anyPerpendicular(dvec3 n) {
  dvec3 other = std::abs(n.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
  return glm::normalize(glm::cross(n, other));
}

dvec3 collideSphere(dvec3 a, dvec3 q, double len, dvec3 centre, double radius) {
  dvec3 fromCentre = q - centre;
  if (glm::dot(fromCentre, fromCentre) >= radius * radius) return q;
  dvec3 toCentre = centre - a;
  double distance = glm::length(toCentre);
  if (distance > 1e-6 * radius && len >= std::abs(radius - distance) && len <= radius + distance) {
    dvec3 axis = toCentre / distance;
    double along = (len * len - radius * radius + distance * distance) / (2.0 * distance);
    double circleRadius = std::sqrt(std::max(len * len - along * along, 0.0));
    dvec3 side = (q - a) - axis * glm::dot(q - a, axis);
    side = safeNormalize(side, anyPerpendicular(axis));
    return a + axis * along + side * circleRadius;
  }
  if (distance < radius) return a + len * safeNormalize(a - centre, safeNormalize(fromCentre, dvec3(0, 1, 0)));
  return centre + safeNormalize(fromCentre, dvec3(0, 1, 0)) * radius;
}

dvec3 sweptSphere(dvec3 from, dvec3 to, dvec3 centre, double radius, bool enabled) {
  dvec3 motion = to - from;
  double a = glm::dot(motion, motion);
  dvec3 offset = from - centre;
  double b = glm::dot(offset, motion);
  double c = glm::dot(offset, offset) - radius * radius;
  if (!enabled) return to;
  if (a < 0.0625 * radius * radius || b >= 0.0) return to;
  if (c <= 0.0) return from;
  double discriminant = b * b - a * c;
  if (discriminant <= 0.0) return to;
  double entry = (-b - std::sqrt(discriminant)) / a;
  return entry < 1.0 ? from + motion * entry : to;
}

dvec3 pushOutOfSpheres(dvec3 p, const Step& step) {
  for (const Sphere& sphere : step.spheres) {
    dvec3 fromCentre = p - sphere.centre;
    if (glm::dot(fromCentre, fromCentre) < sphere.radius * sphere.radius)
      p = sphere.centre + safeNormalize(fromCentre, dvec3(0, 1, 0)) * sphere.radius;
  }
  return p;
}

void dftlStep(ReferenceState& state, const StrandSet& set, const gpu::Strand& strand, const Step& step, dvec3 root,
              dvec3 rootOld) {
  const StepInput& in = step.input;
  double dt = in.dtSeconds;
  uint32_t first = strand.firstParticle, count = strand.particleCount;
  state.positions[first] = root;
  state.velocities[first] = (root - rootOld) / dt;
  dvec3 direction = safeNormalize(glm::dmat3(in.headTransform) * dvec3(strand.directionLocal), dvec3(0, -1, 0));
  dvec3 leader = root, leaderOld = root;
  for (uint32_t i = 1; i < count; ++i) {
    uint32_t k = first + i;
    dvec3 x = state.positions[k];
    dvec3 predicted = x + dt * state.velocities[k] + dt * dt * in.gravity;
    double len = set.restLengths[k];
    dvec3 q = leader + len * safeNormalize(predicted - leader, direction);
    for (const Sphere& sphere : step.spheres) {
      dvec3 swept = sweptSphere(x, q, sphere.centre, sphere.radius, in.guards);
      if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
      q = collideSphere(leader, q, len, sphere.centre, sphere.radius);
    }
    dvec3 correction = q - predicted;
    if (i >= 2) state.velocities[k - 1] = in.velocityDecay * (leader - leaderOld) / dt - in.damping * correction / dt;
    state.positions[k] = q;
    direction = safeNormalize(q - leader, direction);
    leaderOld = x;
    leader = q;
  }
  if (count >= 2) state.velocities[first + count - 1] = in.velocityDecay * (leader - leaderOld) / dt;
}

double constraintStep(dvec3 pa, dvec3 pb, double wa, double wb, double rest, double compliance, double& lambda,
                      dvec3& normal, const StepInput& in) {
  dvec3 d = pb - pa;
  double len = glm::length(d);
  normal = len > 1e-12 ? d / len : dvec3(0, -1, 0);
  double alpha = compliance / (in.dtSeconds * in.dtSeconds);
  double denominator = wa + wb + alpha;
  if (denominator <= 0.0) return 0.0;
  double deltaLambda = (-(len - rest) - (in.method == SolverMethod::Xpbd ? alpha * lambda : 0.0)) / denominator;
  lambda += deltaLambda;
  return deltaLambda;
}

struct PbdStrand {
  std::vector<dvec3>& p;
  const std::vector<double>& w;
  const std::vector<double>& rest;     // per particle (0 at the root)
  const std::vector<double>& bendRest; // per particle from the third on
  std::vector<glm::dvec2>& lambdas;
};

void gaussSeidelPass(PbdStrand& s, const StepInput& in) {
  bool keep = in.method == SolverMethod::Xpbd && in.iterations > 1;
  for (size_t i = 1; i < s.p.size(); ++i) {
    dvec3 normal;
    double lambda = keep ? s.lambdas[i].x : 0.0;
    double dl = constraintStep(s.p[i - 1], s.p[i], s.w[i - 1], s.w[i], s.rest[i], in.stretchCompliance, lambda, normal, in);
    if (keep) s.lambdas[i].x = lambda;
    s.p[i - 1] -= s.w[i - 1] * dl * normal;
    s.p[i] += s.w[i] * dl * normal;
    if (in.bending && i >= 2) {
      double bendLambda = keep ? s.lambdas[i].y : 0.0;
      double db = constraintStep(s.p[i - 2], s.p[i], s.w[i - 2], s.w[i], s.bendRest[i], in.bendCompliance, bendLambda,
                                 normal, in);
      if (keep) s.lambdas[i].y = bendLambda;
      s.p[i - 2] -= s.w[i - 2] * db * normal;
      s.p[i] += s.w[i] * db * normal;
    }
  }
}

void jacobiPass(PbdStrand& s, const StepInput& in) {
  std::vector<glm::dvec4> sums(s.p.size(), glm::dvec4(0.0));
  for (size_t i = 1; i < s.p.size(); ++i) {
    dvec3 normal;
    double lambda = 0.0;
    double dl = constraintStep(s.p[i - 1], s.p[i], s.w[i - 1], s.w[i], s.rest[i], in.stretchCompliance, lambda, normal, in);
    sums[i - 1] += glm::dvec4(-s.w[i - 1] * dl * normal, 1.0);
    sums[i] += glm::dvec4(s.w[i] * dl * normal, 1.0);
    if (in.bending && i >= 2) {
      double db = constraintStep(s.p[i - 2], s.p[i], s.w[i - 2], s.w[i], s.bendRest[i], in.bendCompliance, lambda, normal, in);
      sums[i - 2] += glm::dvec4(-s.w[i - 2] * db * normal, 1.0);
      sums[i] += glm::dvec4(s.w[i] * db * normal, 1.0);
    }
  }
  for (size_t i = 0; i < s.p.size(); ++i)
    if (sums[i].w > 0.0) s.p[i] += in.relaxation * dvec3(sums[i]) / sums[i].w;
}

void pbdStep(ReferenceState& state, const StrandSet& set, const gpu::Strand& strand, const Step& step, dvec3 root,
             dvec3 rootOld) {
  const StepInput& in = step.input;
  double dt = in.dtSeconds;
  uint32_t first = strand.firstParticle, count = strand.particleCount;
  std::vector<dvec3> p(count), previous(count);
  std::vector<double> w(count), rest(count), bendRest(count, 0.0);
  std::vector<glm::dvec2> lambdas(count, glm::dvec2(0.0));
  p[0] = root;
  previous[0] = rootOld;
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t k = first + i;
    w[i] = set.positions[k].w;
    rest[i] = set.restLengths[k];
    if (i >= 2) bendRest[i] = float(glm::distance(glm::vec3(set.restPose[k]), glm::vec3(set.restPose[k - 2])));
    if (i == 0) continue;
    dvec3 x = state.positions[k];
    previous[i] = x;
    dvec3 predicted = w[i] > 0.0 ? x + dt * state.velocities[k] + dt * dt * in.gravity : x;
    for (const Sphere& sphere : step.spheres) predicted = sweptSphere(x, predicted, sphere.centre, sphere.radius, in.guards);
    p[i] = predicted;
  }
  PbdStrand solve{p, w, rest, bendRest, lambdas};
  for (uint32_t iteration = 0; iteration < in.iterations; ++iteration) {
    if (in.method == SolverMethod::PbdJacobi) jacobiPass(solve, in);
    else gaussSeidelPass(solve, in);
    p[0] = root;
    for (uint32_t i = 1; i < count; ++i) p[i] = pushOutOfSpheres(p[i], step);
  }
  state.velocities[first] = (root - rootOld) / dt;
  state.positions[first] = root;
  for (uint32_t i = 1; i < count; ++i) {
    state.velocities[first + i] = in.velocityDecay * (p[i] - previous[i]) / dt;
    state.positions[first + i] = p[i];
  }
}

void resetToRestPose(ReferenceState& state, const StrandSet& set, const gpu::Strand& strand, const StepInput& in,
                     uint32_t& resets) {
  for (uint32_t i = 0; i < strand.particleCount; ++i) {
    uint32_t k = strand.firstParticle + i;
    state.positions[k] = dvec3(in.headTransform * glm::dvec4(dvec3(set.restPose[k]), 1.0));
    state.velocities[k] = dvec3(0.0);
  }
  ++resets;
}

bool strandIsFinite(const ReferenceState& state, const gpu::Strand& strand) {
  for (uint32_t i = 0; i < strand.particleCount; ++i) {
    const dvec3& p = state.positions[strand.firstParticle + i];
    const dvec3& v = state.velocities[strand.firstParticle + i];
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(p[c]) || !std::isfinite(v[c])) return false;
  }
  return true;
}

void writeTangents(ReferenceState& state, uint32_t first, uint32_t count, dvec3 fallback) {
  dvec3 previous = state.positions[first];
  dvec3 current = previous;
  for (uint32_t i = 0; i < count; ++i) {
    dvec3 next = state.positions[first + std::min(i + 1, count - 1)];
    dvec3 tangent = safeNormalize(next - previous, fallback);
    state.tangents[first + i] = tangent;
    fallback = tangent;
    previous = current;
    current = next;
  }
}

// Steps strands [begin, end): every strand touches only its own particles, so ranges run in parallel.
uint32_t stepStrands(ReferenceState& state, const StrandSet& set, const Step& step, size_t begin, size_t end) {
  const StepInput& in = step.input;
  glm::dmat3 rotation = glm::dmat3(in.headTransform);
  uint32_t resets = 0;
  for (size_t s = begin; s < end; ++s) {
    const gpu::Strand& strand = set.strands[s];
    if (strand.particleCount == 0) continue;
    dvec3 root = dvec3(in.headTransform * glm::dvec4(dvec3(strand.rootLocal), 1.0));
    dvec3 rootOld = state.positions[strand.firstParticle];
    if (glm::distance(root, rootOld) > double(float(in.teleportMeters))) resetToRestPose(state, set, strand, in, resets);
    else if (isPbdFamily(in.method)) pbdStep(state, set, strand, step, root, rootOld);
    else dftlStep(state, set, strand, step, root, rootOld);
    if (in.guards && !strandIsFinite(state, strand)) resetToRestPose(state, set, strand, in, resets);
    if (in.writeTangents)
      writeTangents(state, strand.firstParticle, strand.particleCount,
                    safeNormalize(rotation * dvec3(strand.directionLocal), dvec3(0, -1, 0)));
  }
  return resets;
}

} // namespace

ReferenceState referenceInitialState(const StrandSet& set) {
  ReferenceState state;
  for (const glm::vec4& position : set.positions) state.positions.push_back(dvec3(position));
  state.velocities.assign(set.positions.size(), dvec3(0.0));
  state.tangents.assign(set.positions.size(), dvec3(0.0));
  return state;
}

void referenceStep(ReferenceState& state, const StrandSet& set, const StepInput& in,
                   const std::vector<SphereCollider>& colliders, uint32_t threads) {
  if (!(in.dtSeconds > 0.0)) return;
  Step step{in, {}};
  for (const SphereCollider& collider : colliders) // the same inputs the GPU gets (float), stepped in double
    step.spheres.push_back({dvec3(in.headTransform * glm::dvec4(dvec3(glm::vec3(collider.centre)), 1.0)),
                            double(float(collider.radiusMeters))});
  size_t strands = set.strands.size();
  threads = std::max<uint32_t>(1, std::min<size_t>(threads, strands));
  if (threads == 1) {
    state.resets += stepStrands(state, set, step, 0, strands);
    return;
  }
  std::vector<std::thread> workers;
  std::vector<uint32_t> resets(threads, 0);
  for (uint32_t t = 0; t < threads; ++t)
    workers.emplace_back([&, t] { resets[t] = stepStrands(state, set, step, strands * t / threads, strands * (t + 1) / threads); });
  for (std::thread& worker : workers) worker.join();
  for (uint32_t count : resets) state.resets += count;
}

} // namespace hair
