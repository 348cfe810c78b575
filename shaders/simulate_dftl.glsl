// DFTL: one sweep from the root; the collision is resolved at each particle as it settles. Returns
// the realized kinetic energy (unit masses) and the largest realized speed of the step.
vec2 dftlStep(uint strandIndex, uint first, uint count, vec3 root, vec3 rootOld) {
  float dt = step.gravityDt.w;
  vec3 gravity = step.gravityDt.xyz;
  positions[first].xyz = root;
  velocities[first].xyz = (root - rootOld) / dt;
  vec3 direction = safeNormalize(mat3(step.headTransform) * strands[strandIndex].directionLocal.xyz, vec3(0, -1, 0));
  vec2 motion = vec2(0.0);
  vec3 leader = root;    // settled position of particle i-1
  vec3 leaderOld = root; // its position before this step
  for (uint i = 1; i < count; ++i) {
    uint k = first + i;
    vec3 x = positions[k].xyz;
    vec3 predicted = x + dt * velocities[k].xyz + dt * dt * gravity;
    float len = restLengths[k];
    vec3 q = leader + len * safeNormalize(predicted - leader, direction);
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c) {
      vec3 centre = (step.headTransform * vec4(colliders[c].xyz, 1.0)).xyz;
      vec3 swept = sweptSphere(x, q, centre, colliders[c].w);
      if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
      q = collideSphere(leader, q, len, centre, colliders[c].w);
    }
#endif
    vec3 correction = q - predicted; // d_i
    // Explicit damping acts on the realized velocity (leader - leaderOld) / dt, not DFTL's stored one.
    if (i >= 2) velocities[k - 1].xyz = step.velocityDecay * (leader - leaderOld) / dt - step.damping * correction / dt;
    positions[k].xyz = q;
    vec3 realized = (q - x) / dt;
    motion = vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
    direction = safeNormalize(q - leader, direction);
    leaderOld = x;
    leader = q;
  }
  if (count >= 2) velocities[first + count - 1].xyz = step.velocityDecay * (leader - leaderOld) / dt; // d_{n+1} = 0
  return motion;
}
