// The pieces of a DFTL sweep, shared by dftlStep (one substep) and the pipelined stages
// (simulate_dftl_pipelined.glsl), so that the two agree bit for bit.

#ifdef COLLIDERS
// Sphere `sphere`'s part of the settling: the swept guard, then the push out of it.
vec3 collideParticle(vec3 leader, vec3 old, vec3 q, float len, vec3 direction, vec4 sphere) {
  vec3 swept = sweptSphere(old, q, sphere.xyz, sphere.w);
  if (swept != q) q = leader + len * safeNormalize(swept - leader, direction);
  return collideSphere(leader, q, len, sphere.xyz, sphere.w);
}

// The first sphere from `from` on that might move q (kColliderCount when none): the negations of
// the early returns of sweptSphere and collideSphere, with margins, so that a sphere it passes
// over would leave q exactly as it is in collideParticle, whatever the rounding (and NaN) of either.
uint nextCollider(uint row, vec3 old, vec3 q, uint from) {
  uint next = kColliderCount;
  for (uint c = 0u; c < kColliderCount; ++c) {
    vec4 sphere = spheres[row][c];
    vec3 fromCentre = q - sphere.xyz, motion = q - old, offset = old - sphere.xyz;
    float a = dot(motion, motion), b = dot(offset, motion), r2 = sphere.w * sphere.w;
    bool inside = !(dot(fromCentre, fromCentre) >= 1.001 * r2);
    bool sweeps = frame.guards.z != 0.0 && !(a < 0.06 * r2 || b >= 1e-5 * (dot(offset, offset) + a));
    next = next == kColliderCount && c >= from && (inside || sweeps) ? c : next;
  }
  return next;
}

// The two points where the leader's sphere of radius `len` meets the surfaces of spheres s and t,
// the nearer to q first; q for both where the three do not meet.
struct Crease {
  vec3 nearer, farther;
};

Crease creasePoints(vec3 leader, float len, vec4 s, vec4 t, vec3 q) {
  vec3 toS = s.xyz - leader, toT = t.xyz - leader;
  float d = length(toS);
  vec3 ex = toS / d;
  float i = dot(ex, toT);
  vec3 across = toT - i * ex;
  float j = length(across);
  vec3 ey = across / j, ez = cross(ex, ey);
  float x = (len * len - s.w * s.w + d * d) / (2.0 * d);
  float y = (len * len - t.w * t.w + i * i + j * j) / (2.0 * j) - i * x / j;
  float z2 = len * len - x * x - y * y;
  vec3 base = leader + x * ex + y * ey, side = sqrt(max(z2, 0.0)) * ez;
  bool above = dot(q - base, ez) >= 0.0;
  Crease crease = Crease(above ? base + side : base - side, above ? base - side : base + side);
  bool meets = d > 1e-6 * s.w && j > 1e-6 * t.w && z2 >= 0.0 && isFinite(crease.nearer);
  return meets ? crease : Crease(q, q);
}

// Whether q lies inside the sphere. The margin keeps a q that lies on its surface, to rounding,
// outside.
bool sphereHolds(vec4 sphere, vec3 q) {
  vec3 fromCentre = q - sphere.xyz;
  return dot(fromCentre, fromCentre) < (1.0 - 1e-5) * sphere.w * sphere.w;
}

// The first sphere of row `row` but a and b that q lies inside, and its index (kColliderCount and
// sphere 0 where none does).
uint sphereHolding(vec3 q, uint row, uint a, uint b, out vec4 holder) {
  uint found = kColliderCount;
  holder = spheres[row][0];
  for (uint c = 0u; c < kColliderCount; ++c) {
    vec4 sphere = spheres[row][c];
    bool within = c != a && c != b && sphereHolds(sphere, q);
    holder = within && found == kColliderCount ? sphere : holder;
    found = within && found == kColliderCount ? c : found;
  }
  return found;
}

// Takes `candidate` for `settled` when it is free and nearer to q than the nearest so far.
void keepNearestFree(vec3 candidate, bool free, vec3 q, inout vec3 settled, inout float nearest) {
  float distance = dot(candidate - q, candidate - q);
  bool better = free && distance < nearest;
  settled = better ? candidate : settled;
  nearest = better ? distance : nearest;
}

// Where two spheres overlap, the push out of the later one (`mover`, the last that moved q, and
// `pusher`, that sphere) can leave q inside an earlier one: q then goes to where both surfaces meet
// at its segment's length (the nearer of creasePoints). Where three overlap each other (kCreases
// 2), that point can lie inside the third, as in the pit between three spheres: q then goes to the
// nearest of the other points where two of the three meet at that length that lies inside no
// sphere (the first point where none does), all five tested in one scan of the spheres.
vec3 leaveCrease(vec3 leader, float len, vec3 q, uint row, uint mover, vec4 pusher) {
  vec4 inside;
  uint held = sphereHolding(q, row, mover, mover, inside);
  Crease crease = creasePoints(leader, len, inside, pusher, q);
  vec3 settled = crease.nearer;
  if (kCreases >= 2u) {
    vec4 third;
    bool trapped = sphereHolding(crease.nearer, row, held, mover, third) < kColliderCount;
    Crease withInside = creasePoints(leader, len, third, inside, q);
    Crease withPusher = creasePoints(leader, len, third, pusher, q);
    // The five candidates in variables, not an array: lavapipe kept the array in memory, read and
    // written one lane at a time (about a sixth of this search's cost on one thread).
    vec3 c0 = crease.farther, c1 = withInside.nearer, c2 = withInside.farther, c3 = withPusher.nearer,
         c4 = withPusher.farther;
    bool f0 = trapped, f1 = trapped, f2 = trapped, f3 = trapped, f4 = trapped; // free: inside no sphere
    for (uint c = 0u; c < kColliderCount; ++c) {
      vec4 sphere = spheres[row][c];
      f0 = f0 && !sphereHolds(sphere, c0);
      f1 = f1 && !sphereHolds(sphere, c1);
      f2 = f2 && !sphereHolds(sphere, c2);
      f3 = f3 && !sphereHolds(sphere, c3);
      f4 = f4 && !sphereHolds(sphere, c4);
    }
    float nearest = 3.0e38;
    keepNearestFree(c0, f0, q, settled, nearest);
    keepNearestFree(c1, f1, q, settled, nearest);
    keepNearestFree(c2, f2, q, settled, nearest);
    keepNearestFree(c3, f3, q, settled, nearest);
    keepNearestFree(c4, f4, q, settled, nearest);
  }
  return held < kColliderCount && mover < kColliderCount ? settled : q;
}
#endif

// Where a particle settles: predicted under gravity from its position `old` and velocity `v`, put
// `len` from the settled `leader` (along `direction` when that is degenerate), then, with
// colliders, held by the swept guard and moved out of the spheres of row `row` in turn, its length
// kept; where spheres overlap (kCreases), also taken out of the one a later push left it in
// (leaveCrease). `correction` is DFTL's d_i, the follow-the-leader move alone (docs/NUMERICS.md):
// it stands for the pull the leader would have felt, so the leader's velocity takes -s d_i / dt.
// A sphere's push is the sphere's, not the leader's; counted in d_i it had sent the leader into
// the sphere at the next substep, and strands on the head jittered into sharp bends (README,
// "Known limits").
//
// llvmpipe runs an `if` body whether or not a lane takes it, so a loop over the spheres would run
// every sphere's collision for every particle. With 2 to kFoundSpheresMax spheres, the loop below
// runs collideParticle only on the spheres nextCollider finds, in order, as often as the lane of
// the SIMD group with the most of them needs: once where no particle touches two. With one sphere
// there is nothing to skip, and the tests would cost more than they save. With more than 32, where
// Mesa 22.3.6 no longer unrolls nextCollider's loop, lavapipe ran that loop wrong (a frame 12 mm
// off the reference with 33 spheres, 32 of them far away; every sphere in turn is right), so past
// kFoundSpheresMax every sphere is collided with in turn, as the CPU reference does, and the
// crease left the same way.
vec3 settleParticle(vec3 leader, vec3 old, vec3 v, float len, vec3 direction, uint row, out vec3 correction) {
  vec3 predicted = predictPosition(old, v);
  vec3 q = leader + len * safeNormalize(predicted - leader, direction);
  correction = q - predicted;
#ifdef COLLIDERS
  uint mover = kColliderCount; // the last sphere that moved q
  vec4 pusher = spheres[row][0]; // and that sphere
  if (kColliderCount == 1u || kColliderCount > kFoundSpheresMax) {
    for (uint c = 0u; c < kColliderCount; ++c) {
      vec3 before = q;
      q = collideParticle(leader, old, q, len, direction, spheres[row][c]);
      mover = q != before ? c : mover;
      pusher = q != before ? spheres[row][c] : pusher;
    }
  } else {
    for (uint c = nextCollider(row, old, q, 0u); c < kColliderCount;) {
      vec4 sphere = spheres[row][0];
      for (uint k = 1u; k < kColliderCount; ++k) sphere = k == c ? spheres[row][k] : sphere; // selects
      vec3 before = q;
      q = collideParticle(leader, old, q, len, direction, sphere);
      mover = q != before ? c : mover;
      pusher = q != before ? sphere : pusher;
      c = nextCollider(row, old, q, c + 1u);
      if (c >= kColliderCount) break; // the end tested at the bottom too (strands_raster.comp.glsl)
    }
  }
  if (kCreases != 0u) q = leaveCrease(leader, len, q, row, mover, pusher);
#endif
  return q;
}

// The velocity stored for a settled free leader: its realized motion over the substep with the
// explicit decay (not DFTL's stored velocity), less s_damping * d / dt for the correction d of the
// particle after it (zero past the tip). A pinned particle's is its realized motion alone.
vec3 leaderVelocity(vec3 leader, vec3 leaderOld, vec3 correction) {
  float dt = frame.gravityDt.w;
  return frame.velocityDecay * (leader - leaderOld) / dt - frame.damping * correction / dt;
}

// The realized kinetic energy (unit masses) and largest realized speed, with one more particle.
vec2 addMotion(vec2 motion, vec3 q, vec3 old) {
  vec3 realized = (q - old) / frame.gravityDt.w;
  return vec2(motion.x + 0.5 * dot(realized, realized), max(motion.y, length(realized)));
}

// DFTL: the root and the strand's pinned particles after it (kPinned) go where `head` puts their
// rest pose, with their realized velocity; then one sweep settles the free particles from the last
// pinned one, the collision resolved at each particle as it settles. Returns the realized kinetic
// energy (unit masses) and the largest realized speed of the substep's free particles; `finite` says
// whether every position and velocity it wrote is finite.
vec2 dftlStep(mat4 head, Strand strand, uint count, vec3 root, vec3 direction, out bool finite) {
  float dt = frame.gravityDt.w;
  uint pins = kPinned ? clamp(strand.pinnedCount, 1u, count) : 1u;
  v[0] = (root - x[0].xyz) / dt;
  x[0].xyz = root;
  finite = isFinite(v[0]);
  vec3 leader = root;    // settled position of particle i-1
  vec3 leaderOld = root; // its position before this substep
  for (uint i = 1; i < pins; ++i) {
    vec3 old = x[i].xyz, q = restPoseOnHead(head, strand.firstParticle + i);
    v[i] = (q - old) / dt;
    x[i].xyz = q;
    finite = finite && isFinite(v[i]) && isFinite(q);
    direction = safeNormalize(q - leader, direction);
    leaderOld = old;
    leader = q;
    if (i + 1u >= pins) break;
  }
  vec2 motion = vec2(0.0);
  for (uint i = pins; i < count; ++i) {
    vec3 old = x[i].xyz;
    vec3 correction; // d_i
    vec3 q = settleParticle(leader, old, v[i], restLength[i], direction, 0, correction);
    if (i > pins) { // a free leader's velocity
      v[i - 1] = leaderVelocity(leader, leaderOld, correction);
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
  if (count > pins) { // d_{n+1} = 0
    v[count - 1] = leaderVelocity(leader, leaderOld, vec3(0.0));
    finite = finite && isFinite(v[count - 1]);
  }
  return motion;
}
