// PBD and XPBD (Mueller et al. 2007; Macklin, Mueller, Chentanez 2016). Distance constraints between
// neighbours and, with bending on, between each particle and the one two ahead (rest distance from
// the rest pose). XPBD keeps a multiplier per constraint (scratch.x stretch, scratch.y bend) over
// the substep's iterations, so its stiffness follows the compliance, not the iteration count; PBD
// uses the same compliance in the denominator without the multiplier (stiffness then grows with
// iterations, as PBD's does). Gauss-Seidel projects constraints in order along the strand; Jacobi
// sums every constraint's correction from the same positions, then applies the relaxed average.

// Correction of the constraint |pb - pa| = rest along the unit vector from a to b (times its
// inverse-mass-weighted share), updating the XPBD multiplier in `lambda`.
float constraintStep(vec3 pa, vec3 pb, float wa, float wb, float rest, float compliance, inout float lambda,
                     out vec3 normal) {
  vec3 d = pb - pa;
  float len = length(d);
  normal = len > 1e-12 ? d / len : vec3(0.0, -1.0, 0.0);
  float dt = frame.gravityDt.w;
  float alpha = compliance / (dt * dt);
  float denominator = wa + wb + alpha;
  if (denominator <= 0.0) return 0.0;
  float deltaLambda = (-(len - rest) - (kSolver == kSolverXpbd ? alpha * lambda : 0.0)) / denominator;
  lambda += deltaLambda;
  return deltaLambda;
}

const bool kKeepLambdas = kSolver == kSolverXpbd && kIterations > 1; // else each starts at 0

// Each iteration's pass sweeps the strand once with a window of three particles in variables:
// particle i, and the two before it as far as the pass has moved them (or, for Jacobi, as it
// found them, with their corrections so far). A particle no later constraint of the pass touches
// (two back with bending, else one) is pushed out of the spheres and written back. The first pass
// also predicts each particle as it takes it in, and the last sets its velocity as it writes it
// back, so the strand's arrays, which llvmpipe reads and writes one lane at a time, see each
// particle once a pass. The arithmetic is the same, in the same order, as predicting every
// particle, then projecting every constraint and pushing out every particle in each iteration,
// then setting every velocity.

struct Held {
  vec4 x;     // position as the pass has moved it (Jacobi: as it found it); w inverse mass
  vec4 sum;   // Jacobi: the corrections so far (xyz) and how many (w)
  vec3 start; // the last pass: where it was before the substep
};

// Takes particle i into the window; the first pass predicts it (under gravity, held by the swept
// guard), keeping its position before the substep in start[], or, when it is the last pass too,
// in the window.
Held holdParticle(uint i, bool first, bool last) {
  Held h;
  h.x = x[i];
  h.sum = vec4(0.0);
  h.start = h.x.xyz;
  if (first) {
    vec3 old = h.x.xyz;
    vec3 predicted = h.x.w > 0.0 ? predictPosition(old, v[i]) : old;
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c)
      predicted = sweptSphere(old, predicted, spheres[0][c].xyz, spheres[0][c].w);
#endif
    h.x.xyz = predicted;
    if (!last) start[i] = old;
  } else if (last) {
    h.start = start[i];
  }
  return h;
}

// A particle's position after a Jacobi pass: the relaxed average of its corrections.
vec3 relaxed(vec4 p, vec4 sum) { return sum.w > 0.0 ? p.xyz + frame.relaxation * sum.xyz / sum.w : p.xyz; }

// Writes particle j back at the end of its pass, pushed out of the spheres (the PBD solvers'
// inequality constraints); the last pass sets its velocity from its realized motion and adds it
// to `motion` (as dftlStep returns it). The root and the other pinned particles (inverse mass 0,
// kPinned) are not written: they stay where pbdStep put them.
void settle(uint j, Held h, bool last, inout vec2 motion, inout bool finite) {
  if (j == 0u || (kPinned && h.x.w == 0.0)) return;
  vec3 p = pushOutOfSpheres(kSolver == kSolverPbdJacobi ? relaxed(h.x, h.sum) : h.x.xyz);
  x[j].xyz = p;
  if (last) {
    v[j] = frame.velocityDecay * ((p - h.start) / frame.gravityDt.w);
    finite = finite && isFinite(p) && isFinite(v[j]);
    motion = addMotion(motion, p, h.start);
  }
}

// Applies a constraint's correction d along `normal` (from p to q) to its two particles:
// Gauss-Seidel moves them now, Jacobi adds it to their sums.
void correct(inout Held p, inout Held q, float d, vec3 normal) {
  if (kSolver == kSolverPbdJacobi) {
    p.sum += vec4(-p.x.w * d * normal, 1.0);
    q.sum += vec4(q.x.w * d * normal, 1.0);
  } else {
    p.x.xyz = p.x.xyz - p.x.w * d * normal;
    q.x.xyz = q.x.xyz + q.x.w * d * normal;
  }
}

void projectPass(uint count, bool first, bool last, inout vec2 motion, inout bool finite) {
  Held c, a; // particles i - 2 and i - 1
  a.x = x[0];
  a.sum = vec4(0.0);
  a.start = a.x.xyz;
  c = a;
  for (uint i = 1; i < count; ++i) {
    Held b = holdParticle(i, first, last);
    vec3 normal;
    vec4 lambdas = kKeepLambdas && !first ? scratch[i] : vec4(0.0);
    float dl = constraintStep(a.x.xyz, b.x.xyz, a.x.w, b.x.w, restLength[i], frame.stretchCompliance, lambdas.x,
                              normal);
    correct(a, b, dl, normal);
    if (kBending && i >= 2) {
      float db = constraintStep(c.x.xyz, b.x.xyz, c.x.w, b.x.w, bendRest[i], frame.bendCompliance, lambdas.y,
                                normal);
      correct(c, b, db, normal);
    }
    if (kKeepLambdas) scratch[i] = lambdas;
    if (!kBending) settle(i - 1, a, last, motion, finite);
    else if (i >= 2) settle(i - 2, c, last, motion, finite);
    c = a;
    a = b;
    if (i + 1u >= count) break;
  }
  if (kBending && count >= 2) settle(count - 2, c, last, motion, finite);
  settle(count - 1, a, last, motion, finite);
}

// Returns what dftlStep returns. Each kind of pass (first, middle, last) is its own call with
// constant flags, so that none carries another's memory traffic. The pinned particles go where
// `head` puts them first, with their realized velocities, and the passes leave them there.
vec2 pbdStep(mat4 head, Strand strand, uint count, vec3 root, out bool finite) {
  vec3 rootBefore = x[0].xyz;
  x[0].xyz = root; // a pinned root has w = 0; the passes never write it
  vec2 motion = vec2(0.0);
  finite = true;
  for (uint i = 1u; kPinned && i < min(strand.pinnedCount, count); ++i) {
    vec3 pinned = restPoseOnHead(head, strand.firstParticle + i);
    v[i] = (pinned - x[i].xyz) / frame.gravityDt.w;
    x[i].xyz = pinned;
    finite = finite && isFinite(v[i]);
    if (i + 1u >= min(strand.pinnedCount, count)) break;
  }
  if (kIterations == 1) {
    projectPass(count, true, true, motion, finite);
  } else {
    projectPass(count, true, false, motion, finite);
    for (uint iteration = 1; iteration + 1 < kIterations; ++iteration) {
      projectPass(count, false, false, motion, finite);
      if (iteration + 2 >= kIterations) break;
    }
    projectPass(count, false, true, motion, finite);
  }
  v[0] = (root - rootBefore) / frame.gravityDt.w;
  finite = finite && isFinite(v[0]);
  return motion;
}
