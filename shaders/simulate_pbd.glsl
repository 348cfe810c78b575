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
  float dt = step.gravityDt.w;
  float alpha = compliance / (dt * dt);
  float denominator = wa + wb + alpha;
  if (denominator <= 0.0) return 0.0;
  float deltaLambda = (-(len - rest) - (kSolver == kSolverXpbd ? alpha * lambda : 0.0)) / denominator;
  lambda += deltaLambda;
  return deltaLambda;
}

float bendRest(uint k) { return distance(restPose[k].xyz, restPose[k - 2].xyz); }

const bool kKeepLambdas = kSolver == kSolverXpbd && kIterations > 1; // else each starts at 0

void gaussSeidelPass(uint first, uint count) {
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec4 a = positions[k - 1], b = positions[k];
    vec3 normal;
    float lambda = kKeepLambdas ? scratch[k].x : 0.0;
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLengths[k], step.stretchCompliance, lambda, normal);
    if (kKeepLambdas) scratch[k].x = lambda;
    positions[k - 1].xyz = a.xyz - a.w * dl * normal;
    positions[k].xyz = b.xyz + b.w * dl * normal;
    if (kBending && i >= 2) {
      vec4 c = positions[k - 2];
      b = positions[k];
      float bendLambda = kKeepLambdas ? scratch[k].y : 0.0;
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest(k), step.bendCompliance, bendLambda, normal);
      if (kKeepLambdas) scratch[k].y = bendLambda;
      positions[k - 2].xyz = c.xyz - c.w * db * normal;
      positions[k].xyz = b.xyz + b.w * db * normal;
    }
  }
}

void jacobiPass(uint first, uint count) {
  for (uint i = 0; i < count; ++i) scratch[first + i] = vec4(0.0);
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec4 a = positions[k - 1], b = positions[k];
    vec3 normal;
    float lambda = 0.0;
    float dl = constraintStep(a.xyz, b.xyz, a.w, b.w, restLengths[k], step.stretchCompliance, lambda, normal);
    scratch[k - 1] += vec4(-a.w * dl * normal, 1.0);
    scratch[k] += vec4(b.w * dl * normal, 1.0);
    if (kBending && i >= 2) {
      vec4 c = positions[k - 2];
      float db = constraintStep(c.xyz, b.xyz, c.w, b.w, bendRest(k), step.bendCompliance, lambda, normal);
      scratch[k - 2] += vec4(-c.w * db * normal, 1.0);
      scratch[k] += vec4(b.w * db * normal, 1.0);
    }
  }
  for (uint i = 0; i < count; ++i) {
    vec4 sum = scratch[first + i];
    if (sum.w > 0.0) positions[first + i].xyz += step.relaxation * sum.xyz / sum.w;
  }
}

vec2 pbdStep(uint strandIndex, uint first, uint count, vec3 root, vec3 rootOld) {
  float dt = step.gravityDt.w;
  vec3 gravity = step.gravityDt.xyz;
  positions[first].xyz = root;
  previous[first] = vec4(rootOld, 0.0);
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec4 p = positions[k];
    vec3 x = p.xyz;
    previous[k] = vec4(x, 0.0);
    vec3 predicted = p.w > 0.0 ? x + dt * velocities[k].xyz + dt * dt * gravity : x;
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c)
      predicted = sweptSphere(x, predicted, (step.headTransform * vec4(colliders[c].xyz, 1.0)).xyz, colliders[c].w);
#endif
    positions[k].xyz = predicted;
    if (kKeepLambdas) scratch[k] = vec4(0.0);
  }
  for (uint iteration = 0; iteration < kIterations; ++iteration) {
    if (kSolver == kSolverPbdJacobi) jacobiPass(first, count);
    else gaussSeidelPass(first, count);
    positions[first].xyz = root; // a pinned root has w = 0; keep it exact
    for (uint i = 1; i < count; ++i) positions[first + i].xyz = pushOutOfSpheres(positions[first + i].xyz);
  }
  vec2 motion = vec2(0.0);
  velocities[first].xyz = (root - rootOld) / dt;
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec3 realized = (positions[k].xyz - previous[k].xyz) / dt;
    velocities[k].xyz = step.velocityDecay * realized;
    motion = vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
  }
  return motion;
}
