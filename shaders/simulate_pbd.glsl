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

// Both passes sweep the strand once with a window of three particles in variables: particle i,
// and the two before it as far as the pass has moved them (or, for Jacobi, as it found them, with
// their corrections so far). A particle no later constraint of the pass touches (two back with
// bending, else one) is pushed out of the spheres and written back, so the strand's array, which
// llvmpipe reads and writes one lane at a time, is read and written once a particle. The
// arithmetic is the same, in the same order, as projecting every constraint and then every sphere.

// Writes particle j back at the end of its pass, pushed out of the spheres (the PBD solvers'
// inequality constraints). The root is set after the pass instead.
void settle(uint j, vec3 p) {
  if (j > 0u) x[j].xyz = pushOutOfSpheres(p);
}

void gaussSeidelPass(uint count) {
  vec4 c = x[0], a = x[0]; // particles i - 2 and i - 1
  for (uint i = 1; i < count; ++i) {
    vec4 b = x[i];
    vec3 normal;
    vec4 lambdas = kKeepLambdas ? scratch[i] : vec4(0.0);
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLength[i], frame.stretchCompliance, lambdas.x, normal);
    a.xyz = a.xyz - a.w * dl * normal;
    b.xyz = b.xyz + b.w * dl * normal;
    if (kBending && i >= 2) {
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest[i], frame.bendCompliance, lambdas.y, normal);
      c.xyz = c.xyz - c.w * db * normal;
      b.xyz = b.xyz + b.w * db * normal;
    }
    if (kKeepLambdas) scratch[i] = lambdas;
    if (!kBending) settle(i - 1, a.xyz);
    else if (i >= 2) settle(i - 2, c.xyz);
    c = a;
    a = b;
    if (i + 1u >= count) break;
  }
  if (kBending && count >= 2) settle(count - 2, c.xyz);
  settle(count - 1, a.xyz);
}

// A particle's position after a Jacobi pass: the relaxed average of its corrections.
vec3 relaxed(vec4 p, vec4 sum) { return sum.w > 0.0 ? p.xyz + frame.relaxation * sum.xyz / sum.w : p.xyz; }

void jacobiPass(uint count) {
  vec4 c = x[0], a = x[0];                     // particles i - 2 and i - 1
  vec4 sumC = vec4(0.0), sumA = vec4(0.0);     // their corrections (xyz) and how many (w)
  for (uint i = 1; i < count; ++i) {
    vec4 b = x[i], sumB = vec4(0.0);
    vec3 normal;
    float lambda = 0.0;
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLength[i], frame.stretchCompliance, lambda, normal);
    sumA += vec4(-a.w * dl * normal, 1.0);
    sumB += vec4(b.w * dl * normal, 1.0);
    if (kBending && i >= 2) {
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest[i], frame.bendCompliance, lambda, normal);
      sumC += vec4(-c.w * db * normal, 1.0);
      sumB += vec4(b.w * db * normal, 1.0);
    }
    if (!kBending) settle(i - 1, relaxed(a, sumA));
    else if (i >= 2) settle(i - 2, relaxed(c, sumC));
    c = a;
    sumC = sumA;
    a = b;
    sumA = sumB;
    if (i + 1u >= count) break;
  }
  if (kBending && count >= 2) settle(count - 2, relaxed(c, sumC));
  settle(count - 1, relaxed(a, sumA));
}

// Returns what dftlStep returns.
vec2 pbdStep(uint count, vec3 root, out bool finite) {
  float dt = frame.gravityDt.w;
  vec3 gravity = frame.gravityDt.xyz;
  start[0] = x[0].xyz;
  x[0].xyz = root;
  for (uint i = 1; i < count; ++i) {
    vec3 old = x[i].xyz;
    start[i] = old;
    vec3 predicted = x[i].w > 0.0 ? old + dt * v[i] + dt * dt * gravity : old;
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c)
      predicted = sweptSphere(old, predicted, spheres[0][c].xyz, spheres[0][c].w);
#endif
    x[i].xyz = predicted;
    if (kKeepLambdas) scratch[i] = vec4(0.0);
    if (i + 1u >= count) break;
  }
  for (uint iteration = 0; iteration < kIterations; ++iteration) {
    if (kSolver == kSolverPbdJacobi) jacobiPass(count);
    else gaussSeidelPass(count);
    x[0].xyz = root; // a pinned root has w = 0; keep it exact
    if (iteration + 1u >= kIterations) break;
  }
  vec2 motion = vec2(0.0);
  v[0] = (root - start[0]) / dt;
  finite = isFinite(v[0]);
  for (uint i = 1; i < count; ++i) {
    vec3 realized = (x[i].xyz - start[i]) / dt;
    v[i] = frame.velocityDecay * realized;
    finite = finite && isFinite(x[i].xyz) && isFinite(v[i]);
    motion = vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
    if (i + 1u >= count) break;
  }
  return motion;
}
