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

void gaussSeidelPass(uint count) {
  for (uint i = 1; i < count; ++i) {
    vec4 a = x[i - 1], b = x[i];
    vec3 normal;
    float lambda = kKeepLambdas ? scratch[i].x : 0.0;
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLength[i], frame.stretchCompliance, lambda, normal);
    if (kKeepLambdas) scratch[i].x = lambda;
    x[i - 1].xyz = a.xyz - a.w * dl * normal;
    x[i].xyz = b.xyz + b.w * dl * normal;
    if (kBending && i >= 2) {
      vec4 c = x[i - 2];
      b = x[i];
      float bendLambda = kKeepLambdas ? scratch[i].y : 0.0;
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest[i], frame.bendCompliance, bendLambda, normal);
      if (kKeepLambdas) scratch[i].y = bendLambda;
      x[i - 2].xyz = c.xyz - c.w * db * normal;
      x[i].xyz = b.xyz + b.w * db * normal;
    }
    if (i + 1u >= count) break;
  }
}

void jacobiPass(uint count) {
  for (uint i = 0; i < count; ++i) {
    scratch[i] = vec4(0.0);
    if (i + 1u >= count) break;
  }
  for (uint i = 1; i < count; ++i) {
    vec4 a = x[i - 1], b = x[i];
    vec3 normal;
    float lambda = 0.0;
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLength[i], frame.stretchCompliance, lambda, normal);
    scratch[i - 1] += vec4(-a.w * dl * normal, 1.0);
    scratch[i] += vec4(b.w * dl * normal, 1.0);
    if (kBending && i >= 2) {
      vec4 c = x[i - 2];
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest[i], frame.bendCompliance, lambda, normal);
      scratch[i - 2] += vec4(-c.w * db * normal, 1.0);
      scratch[i] += vec4(b.w * db * normal, 1.0);
    }
    if (i + 1u >= count) break;
  }
  for (uint i = 0; i < count; ++i) {
    if (scratch[i].w > 0.0) x[i].xyz += frame.relaxation * scratch[i].xyz / scratch[i].w;
    if (i + 1u >= count) break;
  }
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
    for (uint i = 1; i < count; ++i) {
      x[i].xyz = pushOutOfSpheres(x[i].xyz);
      if (i + 1u >= count) break;
    }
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
