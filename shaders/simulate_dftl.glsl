// DFTL: one sweep from the root; the collision is resolved at each particle as it settles. Returns
// the realized kinetic energy (unit masses) and the largest realized speed of the substep; `finite`
// says whether every position and velocity it wrote is finite.
vec2 dftlStep(uint count, vec3 root, vec3 direction, out bool finite) {
  float dt = frame.gravityDt.w;
  vec3 gravity = frame.gravityDt.xyz;
  v[0] = (root - x[0].xyz) / dt;
  x[0].xyz = root;
  finite = isFinite(v[0]);
  vec2 motion = vec2(0.0);
  vec3 leader = root;    // settled position of particle i-1
  vec3 leaderOld = root; // its position before this substep
  for (uint i = 1; i < count; ++i) {
    vec3 old = x[i].xyz;
    vec3 predicted = old + dt * v[i] + dt * dt * gravity;
    float len = restLength[i];
    vec3 q = leader + len * safeNormalize(predicted - leader, direction);
#ifdef COLLIDERS
    for (uint c = 0; c < kColliderCount; ++c) {
      vec3 swept = sweptSphere(old, q, spheres[c].xyz, spheres[c].w);
      if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
      q = collideSphere(leader, q, len, spheres[c].xyz, spheres[c].w);
    }
#endif
    vec3 correction = q - predicted; // d_i
    // Explicit damping acts on the realized velocity (leader - leaderOld) / dt, not DFTL's stored one.
    if (i >= 2) {
      v[i - 1] = frame.velocityDecay * (leader - leaderOld) / dt - frame.damping * correction / dt;
      finite = finite && isFinite(v[i - 1]);
    }
    x[i].xyz = q;
    finite = finite && isFinite(q);
    vec3 realized = (q - old) / dt;
    motion = vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
    direction = safeNormalize(q - leader, direction);
    leaderOld = old;
    leader = q;
  }
  if (count >= 2) { // d_{n+1} = 0
    v[count - 1] = frame.velocityDecay * (leader - leaderOld) / dt;
    finite = finite && isFinite(v[count - 1]);
  }
  return motion;
}
