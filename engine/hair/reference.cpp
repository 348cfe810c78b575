// The solvers on the CPU, in double (the reference) or float (the CPU baseline). Keep in step with
// shaders/simulate.comp.glsl and the files it includes: same order of operations, same collision
// projections, same fallbacks and guards.
#include "reference.h"

#include <algorithm>
#include <cmath>
#include <thread>

namespace hair {
namespace {

// The solvers in Real: double for the reference the tests compare against, float for the CPU
// baseline, whose precision is the GPU's.
template <typename Real> struct CpuSolver {
  using vec2 = glm::vec<2, Real>;
  using vec3 = glm::vec<3, Real>;
  using vec4 = glm::vec<4, Real>;
  using mat3 = glm::mat<3, 3, Real>;
  using mat4 = glm::mat<4, 4, Real>;
  using State = BasicReferenceState<Real>;

  struct Sphere {
    vec3 centre;
    Real radius;
  };

  struct Step {
    const StepInput& input;
    std::vector<Sphere> spheres; // in simulation space at the end of the step
    uint32_t creases = 0;        // dftlCreases
  };

  static vec3 safeNormalize(vec3 v, vec3 fallback) {
    Real lengthSquared = glm::dot(v, v);
    return lengthSquared > Real(1e-24) ? v / std::sqrt(lengthSquared) : fallback;
  }

  static vec3 anyPerpendicular(vec3 n) {
    vec3 other = std::abs(n.x) < Real(0.9) ? vec3(1, 0, 0) : vec3(0, 1, 0);
    return glm::normalize(glm::cross(n, other));
  }

  static vec3 collideSphere(vec3 a, vec3 q, Real len, vec3 centre, Real radius) {
    vec3 fromCentre = q - centre;
    if (glm::dot(fromCentre, fromCentre) >= radius * radius) return q;
    vec3 toCentre = centre - a;
    Real distance = glm::length(toCentre);
    if (distance > Real(1e-6) * radius && len >= std::abs(radius - distance) && len <= radius + distance) {
      vec3 axis = toCentre / distance;
      Real along = (len * len - radius * radius + distance * distance) / (Real(2) * distance);
      Real circleRadius = std::sqrt(std::max(len * len - along * along, Real(0)));
      vec3 side = (q - a) - axis * glm::dot(q - a, axis);
      side = safeNormalize(side, anyPerpendicular(axis));
      return a + axis * along + side * circleRadius;
    }
    if (distance < radius) return a + len * safeNormalize(a - centre, safeNormalize(fromCentre, vec3(0, 1, 0)));
    return centre + safeNormalize(fromCentre, vec3(0, 1, 0)) * radius;
  }

  // simulate_dftl.glsl's creasePoints, sphereHolding and leaveCrease.
  struct Crease {
    vec3 nearer, farther;
  };

  static Crease creasePoints(vec3 leader, Real len, const Sphere& s, const Sphere& t, vec3 q) {
    vec3 toS = s.centre - leader, toT = t.centre - leader;
    Real d = glm::length(toS);
    vec3 ex = toS / d;
    Real i = glm::dot(ex, toT);
    vec3 across = toT - i * ex;
    Real j = glm::length(across);
    vec3 ey = across / j, ez = glm::cross(ex, ey);
    Real x = (len * len - s.radius * s.radius + d * d) / (Real(2) * d);
    Real y = (len * len - t.radius * t.radius + i * i + j * j) / (Real(2) * j) - i * x / j;
    Real z2 = len * len - x * x - y * y;
    vec3 base = leader + x * ex + y * ey, side = std::sqrt(std::max(z2, Real(0))) * ez;
    bool above = glm::dot(q - base, ez) >= 0;
    vec3 nearer = above ? base + side : base - side, farther = above ? base - side : base + side;
    bool finite = std::isfinite(nearer.x) && std::isfinite(nearer.y) && std::isfinite(nearer.z);
    bool meets = d > Real(1e-6) * s.radius && j > Real(1e-6) * t.radius && z2 >= 0 && finite;
    return meets ? Crease{nearer, farther} : Crease{q, q};
  }

  // The first sphere but a and b that q lies inside (spheres.size() where none does).
  static size_t sphereHolding(vec3 q, const std::vector<Sphere>& spheres, size_t a, size_t b) {
    for (size_t c = 0; c < spheres.size(); ++c) {
      vec3 fromCentre = q - spheres[c].centre;
      Real r2 = spheres[c].radius * spheres[c].radius;
      if (c != a && c != b && glm::dot(fromCentre, fromCentre) < (Real(1) - Real(1e-5)) * r2) return c;
    }
    return spheres.size();
  }

  static vec3 leaveCrease(vec3 leader, Real len, vec3 q, const std::vector<Sphere>& spheres, size_t mover,
                          uint32_t creases) {
    size_t n = spheres.size();
    if (mover >= n) return q;
    size_t inside = sphereHolding(q, spheres, mover, mover);
    if (inside == n) return q;
    Crease crease = creasePoints(leader, len, spheres[inside], spheres[mover], q);
    size_t third = creases >= 2 ? sphereHolding(crease.nearer, spheres, inside, mover) : n;
    if (third == n) return crease.nearer;
    // That point lies inside a third sphere: the nearest to q of the other points where two of the
    // three meet at the segment's length that lies inside no sphere.
    Crease withInside = creasePoints(leader, len, spheres[third], spheres[inside], q);
    Crease withMover = creasePoints(leader, len, spheres[third], spheres[mover], q);
    vec3 best = crease.nearer;
    Real nearest = Real(3.0e38);
    for (vec3 candidate :
         {crease.farther, withInside.nearer, withInside.farther, withMover.nearer, withMover.farther}) {
      Real distance = glm::dot(candidate - q, candidate - q);
      if (sphereHolding(candidate, spheres, n, n) == n && distance < nearest) {
        best = candidate;
        nearest = distance;
      }
    }
    return best;
  }

  static vec3 sweptSphere(vec3 from, vec3 to, vec3 centre, Real radius, bool enabled) {
    vec3 motion = to - from;
    Real a = glm::dot(motion, motion);
    vec3 offset = from - centre;
    Real b = glm::dot(offset, motion);
    Real c = glm::dot(offset, offset) - radius * radius;
    if (!enabled) return to;
    if (a < Real(0.0625) * radius * radius || b >= 0) return to;
    if (c <= 0) return from;
    Real discriminant = b * b - a * c;
    if (discriminant <= 0) return to;
    Real entry = (-b - std::sqrt(discriminant)) / a;
    return entry < 1 ? from + motion * entry : to;
  }

  static vec3 pushOutOfSpheres(vec3 p, const Step& step) {
    for (const Sphere& sphere : step.spheres) {
      vec3 fromCentre = p - sphere.centre;
      if (glm::dot(fromCentre, fromCentre) < sphere.radius * sphere.radius)
        p = sphere.centre + safeNormalize(fromCentre, vec3(0, 1, 0)) * sphere.radius;
    }
    return p;
  }

  // Where the step's head transform puts particle k's rest pose: a pinned particle's place, and
  // every particle's in a reset (simulate.comp.glsl's restPoseOnHead).
  static vec3 restPoseOnHead(const StrandSet& set, uint32_t k, const StepInput& in) {
    return vec3(mat4(in.headTransform) * vec4(vec3(set.restPose[k]), 1.0));
  }

  // simulate_dftl.glsl's leaderVelocity: the settled free leader's realized motion with the decay,
  // less s_damping d / dt for the next particle's correction d (zero past the tip).
  static vec3 leaderVelocity(vec3 leader, vec3 leaderOld, vec3 correction, const StepInput& in) {
    Real dt = in.dtSeconds;
    return Real(in.velocityDecay) * (leader - leaderOld) / dt - Real(in.damping) * correction / dt;
  }

  // The root and the particles pinned after it ride with the head, with their realized velocities;
  // then the sweep settles the free particles from the last pinned one (simulate_dftl.glsl dftlStep).
  static void dftlStep(State& state, const StrandSet& set, const gpu::Strand& strand, const Step& step, vec3 root,
                       vec3 rootOld) {
    const StepInput& in = step.input;
    Real dt = in.dtSeconds;
    uint32_t first = strand.firstParticle, count = strand.particleCount;
    uint32_t pins = std::clamp(strand.pinnedCount, 1u, std::max(count, 1u));
    state.positions[first] = root;
    state.velocities[first] = (root - rootOld) / dt;
    vec3 direction = safeNormalize(mat3(in.headTransform) * vec3(strand.directionLocal), vec3(0, -1, 0));
    vec3 leader = root, leaderOld = root;
    for (uint32_t i = 1; i < pins; ++i) {
      uint32_t k = first + i;
      vec3 old = state.positions[k], q = restPoseOnHead(set, k, in);
      state.velocities[k] = (q - old) / dt;
      state.positions[k] = q;
      direction = safeNormalize(q - leader, direction);
      leaderOld = old;
      leader = q;
    }
    for (uint32_t i = pins; i < count; ++i) {
      uint32_t k = first + i;
      vec3 x = state.positions[k];
      vec3 predicted = x + dt * state.velocities[k] + dt * dt * vec3(in.gravity);
      Real len = set.restLengths[k];
      vec3 q = leader + len * safeNormalize(predicted - leader, direction);
      vec3 correction = q - predicted; // d_i: the follow-the-leader move alone (settleParticle in simulate_dftl.glsl)
      size_t mover = step.spheres.size(); // the last sphere that moved q
      for (size_t c = 0; c < step.spheres.size(); ++c) {
        const Sphere& sphere = step.spheres[c];
        vec3 before = q;
        vec3 swept = sweptSphere(x, q, sphere.centre, sphere.radius, in.guards);
        if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
        q = collideSphere(leader, q, len, sphere.centre, sphere.radius);
        if (q != before) mover = c;
      }
      if (step.creases) q = leaveCrease(leader, len, q, step.spheres, mover, step.creases);
      if (i > pins) state.velocities[k - 1] = leaderVelocity(leader, leaderOld, correction, in); // a free leader's
      state.positions[k] = q;
      direction = safeNormalize(q - leader, direction);
      leaderOld = x;
      leader = q;
    }
    if (count > pins) state.velocities[first + count - 1] = leaderVelocity(leader, leaderOld, vec3(0.0), in);
  }

  static Real constraintStep(vec3 pa, vec3 pb, Real wa, Real wb, Real rest, Real compliance, Real& lambda, vec3& normal,
                             const StepInput& in) {
    vec3 d = pb - pa;
    Real len = glm::length(d);
    normal = len > 1e-12 ? d / len : vec3(0, -1, 0);
    Real alpha = compliance / (in.dtSeconds * in.dtSeconds);
    Real denominator = wa + wb + alpha;
    if (denominator <= 0.0) return 0.0;
    Real deltaLambda = (-(len - rest) - (in.method == SolverMethod::Xpbd ? alpha * lambda : 0.0)) / denominator;
    lambda += deltaLambda;
    return deltaLambda;
  }

  struct PbdStrand {
    std::vector<vec3>& p;
    const std::vector<Real>& w;
    const std::vector<Real>& rest;     // per particle (0 at the root)
    const std::vector<Real>& bendRest; // per particle from the third on
    std::vector<vec2>& lambdas;
  };

  static void gaussSeidelPass(PbdStrand& s, const StepInput& in) {
    bool keep = in.method == SolverMethod::Xpbd && in.iterations > 1;
    for (size_t i = 1; i < s.p.size(); ++i) {
      vec3 normal;
      Real lambda = keep ? s.lambdas[i].x : 0.0;
      Real dl =
          constraintStep(s.p[i - 1], s.p[i], s.w[i - 1], s.w[i], s.rest[i], in.stretchCompliance, lambda, normal, in);
      if (keep) s.lambdas[i].x = lambda;
      s.p[i - 1] -= s.w[i - 1] * dl * normal;
      s.p[i] += s.w[i] * dl * normal;
      if (in.bending && i >= 2) {
        Real bendLambda = keep ? s.lambdas[i].y : 0.0;
        Real db = constraintStep(s.p[i - 2], s.p[i], s.w[i - 2], s.w[i], s.bendRest[i], in.bendCompliance, bendLambda,
                                 normal, in);
        if (keep) s.lambdas[i].y = bendLambda;
        s.p[i - 2] -= s.w[i - 2] * db * normal;
        s.p[i] += s.w[i] * db * normal;
      }
    }
  }

  static void jacobiPass(PbdStrand& s, const StepInput& in) {
    std::vector<vec4> sums(s.p.size(), vec4(0.0));
    for (size_t i = 1; i < s.p.size(); ++i) {
      vec3 normal;
      Real lambda = 0.0;
      Real dl =
          constraintStep(s.p[i - 1], s.p[i], s.w[i - 1], s.w[i], s.rest[i], in.stretchCompliance, lambda, normal, in);
      sums[i - 1] += vec4(-s.w[i - 1] * dl * normal, 1.0);
      sums[i] += vec4(s.w[i] * dl * normal, 1.0);
      if (in.bending && i >= 2) {
        Real db = constraintStep(s.p[i - 2], s.p[i], s.w[i - 2], s.w[i], s.bendRest[i], in.bendCompliance, lambda,
                                 normal, in);
        sums[i - 2] += vec4(-s.w[i - 2] * db * normal, 1.0);
        sums[i] += vec4(s.w[i] * db * normal, 1.0);
      }
    }
    for (size_t i = 0; i < s.p.size(); ++i)
      if (sums[i].w > 0.0) s.p[i] += Real(in.relaxation) * vec3(sums[i]) / sums[i].w;
  }

  static void pbdStep(State& state, const StrandSet& set, const gpu::Strand& strand, const Step& step, vec3 root,
                      vec3 rootOld) {
    const StepInput& in = step.input;
    Real dt = in.dtSeconds;
    uint32_t first = strand.firstParticle, count = strand.particleCount;
    std::vector<vec3> p(count), previous(count);
    std::vector<Real> w(count), rest(count), bendRest(count, 0.0);
    std::vector<vec2> lambdas(count, vec2(0.0));
    p[0] = root;
    previous[0] = rootOld;
    for (uint32_t i = 0; i < count; ++i) {
      uint32_t k = first + i;
      w[i] = set.positions[k].w;
      rest[i] = set.restLengths[k];
      if (i >= 2) bendRest[i] = float(glm::distance(glm::vec3(set.restPose[k]), glm::vec3(set.restPose[k - 2])));
      if (i == 0) continue;
      vec3 x = state.positions[k];
      previous[i] = x;
      if (i < strand.pinnedCount) { // rides with the head, as the root; the passes leave it there (w = 0)
        p[i] = restPoseOnHead(set, k, in);
        continue;
      }
      vec3 predicted = w[i] > 0.0 ? x + dt * state.velocities[k] + dt * dt * vec3(in.gravity) : x;
      for (const Sphere& sphere : step.spheres)
        predicted = sweptSphere(x, predicted, sphere.centre, sphere.radius, in.guards);
      p[i] = predicted;
    }
    PbdStrand solve{p, w, rest, bendRest, lambdas};
    for (uint32_t iteration = 0; iteration < in.iterations; ++iteration) {
      if (in.method == SolverMethod::PbdJacobi)
        jacobiPass(solve, in);
      else
        gaussSeidelPass(solve, in);
      p[0] = root;
      for (uint32_t i = std::max(strand.pinnedCount, 1u); i < count; ++i)
        p[i] = pushOutOfSpheres(p[i], step);
    }
    state.velocities[first] = (root - rootOld) / dt;
    state.positions[first] = root;
    for (uint32_t i = 1; i < count; ++i) {
      Real decay = i < strand.pinnedCount ? Real(1) : Real(in.velocityDecay);
      state.velocities[first + i] = decay * (p[i] - previous[i]) / dt;
      state.positions[first + i] = p[i];
    }
  }

  static void resetToRestPose(State& state, const StrandSet& set, const gpu::Strand& strand, const StepInput& in,
                              uint32_t& resets) {
    for (uint32_t i = 0; i < strand.particleCount; ++i) {
      uint32_t k = strand.firstParticle + i;
      state.positions[k] = restPoseOnHead(set, k, in);
      state.velocities[k] = vec3(0.0);
    }
    ++resets;
  }

  static bool strandIsFinite(const State& state, const gpu::Strand& strand) {
    for (uint32_t i = 0; i < strand.particleCount; ++i) {
      const vec3& p = state.positions[strand.firstParticle + i];
      const vec3& v = state.velocities[strand.firstParticle + i];
      for (int c = 0; c < 3; ++c)
        if (!std::isfinite(p[c]) || !std::isfinite(v[c])) return false;
    }
    return true;
  }

  // simulate.comp.glsl's strandTangent.
  static vec3 strandTangent(vec3 previous, vec3 current, vec3 next, vec3 fallback) {
    vec3 across = next - previous, after = next - current, before = current - previous;
    bool folded = !(glm::dot(across, across) > Real(1e-4) * (glm::dot(after, after) + glm::dot(before, before)));
    return folded ? fallback : safeNormalize(across, fallback);
  }

  static void writeTangents(State& state, uint32_t first, uint32_t count, vec3 fallback) {
    vec3 previous = state.positions[first];
    vec3 current = previous;
    for (uint32_t i = 0; i < count; ++i) {
      vec3 next = state.positions[first + std::min(i + 1, count - 1)];
      vec3 tangent = strandTangent(previous, current, next, fallback);
      state.tangents[first + i] = tangent;
      fallback = tangent;
      previous = current;
      current = next;
    }
  }

  // Steps strands [begin, end): every strand touches only its own particles, so ranges run in parallel.
  static uint32_t stepStrands(State& state, const StrandSet& set, const Step& step, size_t begin, size_t end) {
    const StepInput& in = step.input;
    mat3 rotation = mat3(in.headTransform);
    uint32_t resets = 0;
    for (size_t s = begin; s < end; ++s) {
      const gpu::Strand& strand = set.strands[s];
      if (strand.particleCount == 0) continue;
      vec3 root = vec3(mat4(in.headTransform) * vec4(vec3(strand.rootLocal), 1.0));
      vec3 rootOld = state.positions[strand.firstParticle];
      if (glm::distance(root, rootOld) > Real(float(in.teleportMeters)))
        resetToRestPose(state, set, strand, in, resets);
      else if (isPbdFamily(in.method))
        pbdStep(state, set, strand, step, root, rootOld);
      else
        dftlStep(state, set, strand, step, root, rootOld);
      if (in.guards && !strandIsFinite(state, strand)) resetToRestPose(state, set, strand, in, resets);
      if (in.writeTangents)
        writeTangents(state, strand.firstParticle, strand.particleCount,
                      safeNormalize(rotation * vec3(strand.directionLocal), vec3(0, -1, 0)));
    }
    return resets;
  }
};

} // namespace

template <typename Real> BasicReferenceState<Real> referenceInitialState(const StrandSet& set) {
  using vec3 = glm::vec<3, Real>;
  BasicReferenceState<Real> state;
  for (const glm::vec4& position : set.positions)
    state.positions.push_back(vec3(glm::vec3(position)));
  state.velocities.assign(set.positions.size(), vec3(0));
  state.tangents.assign(set.positions.size(), vec3(0));
  return state;
}

template <typename Real>
void referenceStep(BasicReferenceState<Real>& state, const StrandSet& set, const StepInput& in,
                   const std::vector<SphereCollider>& colliders, uint32_t threads) {
  using S = CpuSolver<Real>;
  using vec3 = typename S::vec3;
  if (!(in.dtSeconds > 0.0)) return;
  typename S::Step step{in, {}, dftlCreases(colliders)};
  for (const SphereCollider& collider : colliders) // the same inputs the GPU gets (float)
    step.spheres.push_back(
        {vec3(typename S::mat4(in.headTransform) * typename S::vec4(vec3(glm::vec3(collider.centre)), 1)),
         Real(float(collider.radiusMeters))});
  size_t strands = set.strands.size();
  threads = std::max<uint32_t>(1, std::min<size_t>(threads, strands));
  if (threads == 1) {
    state.resets += S::stepStrands(state, set, step, 0, strands);
    return;
  }
  std::vector<std::thread> workers;
  std::vector<uint32_t> resets(threads, 0);
  for (uint32_t t = 0; t < threads; ++t)
    workers.emplace_back(
        [&, t] { resets[t] = S::stepStrands(state, set, step, strands * t / threads, strands * (t + 1) / threads); });
  for (std::thread& worker : workers)
    worker.join();
  for (uint32_t count : resets)
    state.resets += count;
}

template BasicReferenceState<double> referenceInitialState<double>(const StrandSet&);
template BasicReferenceState<float> referenceInitialState<float>(const StrandSet&);
template void referenceStep<double>(BasicReferenceState<double>&, const StrandSet&, const StepInput&,
                                    const std::vector<SphereCollider>&, uint32_t);
template void referenceStep<float>(BasicReferenceState<float>&, const StrandSet&, const StepInput&,
                                   const std::vector<SphereCollider>&, uint32_t);

} // namespace hair
