// The pieces of a DFTL sweep, shared by dftlStep (one substep) and the pipelined stages
// (simulate_dftl_pipelined.glsl), so that the two agree bit for bit.

// Where a particle settles: predicted under gravity from its position `old` and velocity `v`, put
// `len` from the settled `leader` (along `direction` when that is degenerate), then, with
// colliders, held by the swept guard and moved out of the spheres of row `row`, its length kept.
// `predicted` is the prediction, for the DFTL correction q - predicted.
vec3 settleParticle(vec3 leader, vec3 old, vec3 v, float len, vec3 direction, uint row, out vec3 predicted) {
  predicted = predictPosition(old, v);
  vec3 q = leader + len * safeNormalize(predicted - leader, direction);
#ifdef COLLIDERS
  for (uint c = 0; c < kColliderCount; ++c) {
    vec4 sphere = spheres[row][c];
    vec3 swept = sweptSphere(old, q, sphere.xyz, sphere.w);
    if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
    q = collideSphere(leader, q, len, sphere.xyz, sphere.w);
  }
#endif
  return q;
}

// The velocity stored for a settled leader: its realized motion over the substep with the explicit
// decay (not DFTL's stored velocity); the caller subtracts s_damping * d_{i+1} / dt, none past the tip.
vec3 leaderVelocity(vec3 leader, vec3 leaderOld) {
  return frame.velocityDecay * (leader - leaderOld) / frame.gravityDt.w;
}

// The realized kinetic energy (unit masses) and largest realized speed, with one more particle.
vec2 addMotion(vec2 motion, vec3 q, vec3 old) {
  vec3 realized = (q - old) / frame.gravityDt.w;
  return vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
}

// DFTL: one sweep from the root; the collision is resolved at each particle as it settles. Returns
// the realized kinetic energy (unit masses) and the largest realized speed of the substep; `finite`
// says whether every position and velocity it wrote is finite.
vec2 dftlStep(uint count, vec3 root, vec3 direction, out bool finite) {
  float dt = frame.gravityDt.w;
  v[0] = (root - x[0].xyz) / dt;
  x[0].xyz = root;
  finite = isFinite(v[0]);
  vec2 motion = vec2(0.0);
  vec3 leader = root;    // settled position of particle i-1
  vec3 leaderOld = root; // its position before this substep
  for (uint i = 1; i < count; ++i) {
    vec3 old = x[i].xyz;
    vec3 predicted;
    vec3 q = settleParticle(leader, old, v[i], restLength[i], direction, 0, predicted);
    vec3 correction = q - predicted; // d_i
    if (i >= 2) {
      v[i - 1] = leaderVelocity(leader, leaderOld) - frame.damping * correction / dt;
      finite = finite && isFinite(v[i - 1]);
    }
    x[i].xyz = q;
    finite = finite && isFinite(q);
    motion = addMotion(motion, q, old);
    direction = safeNormalize(q - leader, direction);
    leaderOld = old;
    leader = q;
    if (i + 1u >= count) break;
  }
  if (count >= 2) { // d_{n+1} = 0
    v[count - 1] = leaderVelocity(leader, leaderOld);
    finite = finite && isFinite(v[count - 1]);
  }
  return motion;
}
