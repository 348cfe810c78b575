// DFTL with up to kMaxStages substeps pipelined through one sweep of the strand.
//
// A DFTL substep settles particle i from the settled particle i - 1 (its leader) and particle i's
// state after the previous substep; the velocity of particle i - 1 needs particle i's correction.
// So substep g can settle particle i as soon as substep g - 1 has settled particles i and i + 1.
// Stage s (substep base + s) therefore works one particle behind stage s - 1: at step t, after
// stage s - 1 has settled particle t - s + 1 (and with it the velocity of t - s), stage s settles
// particle t - s from that velocity and stage s - 1's previous position of it. Every stage is its
// own set of variables, so the strand's state between substeps never goes to memory: on lavapipe
// each indexed access of the invocation's arrays is code for one SIMD lane at a time (about 40% of
// a profile of the kernel that stepped the arrays once per substep), and on a GPU those arrays are
// local memory. Each stage is built from the pieces dftlStep uses (simulate_dftl.glsl), in the
// same order, so the result is the same bit for bit. The root and the particles pinned after it
// (Strand::pinnedCount) need no sweep: every stage puts them where its head does before the sweep
// starts at the first free particle, where a sweep over them had worked out a pinned place at every
// particle of every stage (llvmpipe runs an `if` body whatever the condition).
//
// A guard (a root teleport, or a non-finite value with the guards on) needs the strand reset at the
// end of that substep and the later substeps run from the rest pose, which a pipeline that has
// already started them cannot do. The sweep notes the first substep that needed a reset; the caller
// then resets the strand there and runs the substeps after it one at a time (dftlStep).

struct Stage {
  vec3 direction;     // the sweep's fallback direction: the root's growth direction, then the last segment's
  vec3 leader;        // settled position of the particle before the one in hand
  vec3 leaderOld;     // the leader's position before this substep
  vec4 settled;       // the particle settled this step: xyz position, w rest length
  vec4 settledBefore; // the one settled a step earlier (what the next stage takes)
  vec3 velocity;      // the velocity settled this step: particle i - 1's, or a pinned particle's own
  bool finite;        // every position and velocity it settled is finite
  bool teleported;    // the root jumped more than the teleport distance
  vec2 motion;        // kStats: realized kinetic energy and largest realized speed
};

Stage beginStage(uint stage, mat4 head, Strand strand) {
  Stage st;
  st.direction = rootGrowthDirection(head, strand);
  st.leader = vec3(0.0);
  st.leaderOld = vec3(0.0);
  st.settled = vec4(0.0);
  st.settledBefore = vec4(0.0);
  st.velocity = vec3(0.0);
  st.finite = true;
  st.teleported = false;
  st.motion = vec2(0.0);
  placeSpheres(stage, head);
  return st;
}

// Particle i of the strand's pinned prefix (0, the root, to the strand's pins - 1), at position `old`
// before this stage's substep, goes where `head` puts it, with its realized velocity: dftlStep's
// root and pinned particles, from the same pieces. Leaves the particle in `settled`.
void pinStage(inout Stage st, mat4 head, Strand strand, int i, vec3 old, float len) {
  vec3 q = i == 0 ? rootPosition(head, strand) : restPoseOnHead(head, strand.firstParticle + uint(i));
  st.velocity = (q - old) / frame.gravityDt.w;
  st.finite = st.finite && isFinite(st.velocity) && (i == 0 || isFinite(q));
  if (i == 0) {
    st.teleported = distance(q, old) > frame.guards.x;
  } else {
    st.direction = safeNormalize(q - st.leader, st.direction);
  }
  st.leaderOld = old;
  st.leader = q;
  st.settled = vec4(q, len);
}

// One step of a stage: free particle i (past the pinned prefix, `pins` long; while the pipeline
// fills and drains, i may lie outside the free part, and nothing it computes then is used) from its
// previous-substep position and rest length (`before`) and velocity `v`. dftlStep's loop body, from
// the same pieces.
void advanceStage(inout Stage st, uint stage, int i, int pins, int count, vec4 before, vec3 v) {
  vec3 old = before.xyz;
  float len = before.w;
  vec3 correction; // d_i
  vec3 q = settleParticle(st.leader, old, v, len, st.direction, stage, correction);
  vec3 velocity = leaderVelocity(st.leader, st.leaderOld, i == count ? vec3(0.0) : correction); // d_{n+1} = 0
  if (i > pins && i <= count) st.finite = st.finite && isFinite(velocity); // particle i - 1's, a free one's
  if (i >= pins && i < count) {
    st.finite = st.finite && isFinite(q);
    if (kStats) st.motion = addMotion(st.motion, q, old);
    st.direction = safeNormalize(q - st.leader, st.direction);
    st.leaderOld = old;
    st.leader = q;
  }
  st.settledBefore = st.settled;
  st.settled = vec4(q, len);
  st.velocity = velocity;
}

// Where a chunk's sweep leaves particle i: to x[] for the next chunk, or, from the last, to the
// buffers with the tangent of particle i - 1 (as writeTangents: from particle i - 2, 0 at the root,
// to i; `previous` and `beforePrevious` are the last two positions, `fallback` the last tangent).
struct Written {
  vec3 previous, beforePrevious, fallback;
};

void writeParticle(uint first, int i, vec4 settled, bool lastChunk, inout Written w) {
  if (!lastChunk) {
    x[i].xyz = settled.xyz;
    return;
  }
  vec3 p = settled.xyz;
  positions[first + i].xyz = p;
  if (kStats) { // for writeStats: the position with its inverse mass (w, which nothing writes, so the
    // texel view's value is current), and the rest length
    x[i] = vec4(p, texelFetch(positionsIn, int(first) + i).w);
    restLength[i] = settled.w;
  }
  if (i == 0) w.beforePrevious = p;
  if (i >= 1) {
    vec3 tangent = strandTangent(i >= 2 ? w.beforePrevious : w.previous, w.previous, p, w.fallback);
    tangents[first + i - 1] = packUnitVector(tangent);
    w.fallback = tangent;
    w.beforePrevious = w.previous;
  }
  w.previous = p;
}

void writeVelocity(uint first, int i, vec3 velocity, bool lastChunk) {
  if (lastChunk)
    velocities[first + i].xyz = velocity;
  else
    v[i] = velocity;
}

// One sweep through a chunk of substeps, base to base + running - 1 (running <= kStages). The first
// chunk takes the strand from the buffers, later ones from x[] and v[]; the last writes the result
// to the buffers, with the tangents, earlier ones to x[] and v[]. The pinned prefix goes first, every
// stage at each of its particles (it needs no sweep: each stage puts it where its head does), then
// the sweep pipelines the free particles. Notes the first substep that needed a reset, and leaves
// the chunk's last substep's motion.
void sweepChunk(Strand strand, uint first, int n, uint base, bool firstChunk, bool lastChunk, vec3 tangentFallback,
                inout uint firstReset, inout bool resetByTeleport, inout vec2 motion) {
  uint running = min(kStages, frame.substeps - base);
  mat4 h0 = substepHead(base), h1 = h0, h2 = h0, h3 = h0;
  if (kStages > 1) h1 = substepHead(min(base + 1, frame.substeps - 1));
  if (kStages > 2) h2 = substepHead(min(base + 2, frame.substeps - 1));
  if (kStages > 3) h3 = substepHead(min(base + 3, frame.substeps - 1));
  Stage s0 = beginStage(0, h0, strand), s1 = s0, s2 = s0, s3 = s0;
  if (kStages > 1) s1 = beginStage(1, h1, strand);
  if (kStages > 2) s2 = beginStage(2, h2, strand);
  if (kStages > 3) s3 = beginStage(3, h3, strand);
  Written written = Written(vec3(0.0), vec3(0.0), tangentFallback);
  int pins = kPinned ? clamp(int(strand.pinnedCount), 1, n) : 1;
  for (int i = 0; i < pins; ++i) {
    vec3 old = firstChunk ? texelFetch(positionsIn, int(first) + i).xyz : x[i].xyz;
    float len = texelFetch(restLengths, int(first) + i).x;
    pinStage(s0, h0, strand, i, old, len);
    if (kStages > 1) pinStage(s1, h1, strand, i, s0.settled.xyz, len);
    if (kStages > 2) pinStage(s2, h2, strand, i, s1.settled.xyz, len);
    if (kStages > 3) pinStage(s3, h3, strand, i, s2.settled.xyz, len);
    Stage last = running >= 4 ? s3 : running == 3 ? s2 : running == 2 ? s1 : s0;
    writeVelocity(first, i, last.velocity, lastChunk);
    writeParticle(first, i, last.settled, lastChunk, written);
    if (i + 1 >= pins) break;
  }

  int lag = int(running - 1); // the last running stage settles particle t - lag at step t
  for (int t = pins; t <= n + lag; ++t) {
    int k = min(t, n - 1); // past the tip (the pipeline draining) stage 0's input is unused
    vec4 before = vec4(0.0, 0.0, 0.0, texelFetch(restLengths, int(first) + k).x);
    vec3 velocity;
    if (firstChunk) {
      before.xyz = texelFetch(positionsIn, int(first) + k).xyz;
      velocity = texelFetch(velocitiesIn, int(first) + k).xyz;
    } else {
      before.xyz = x[k].xyz;
      velocity = v[k];
    }
    // Earlier stages first: each takes the velocity the stage before it settled in this step,
    // and the position it settled in the step before.
    advanceStage(s0, 0, t, pins, n, before, velocity);
    if (kStages > 1) advanceStage(s1, 1, t - 1, pins, n, s0.settledBefore, s0.velocity);
    if (kStages > 2) advanceStage(s2, 2, t - 2, pins, n, s1.settledBefore, s1.velocity);
    if (kStages > 3) advanceStage(s3, 3, t - 3, pins, n, s2.settledBefore, s2.velocity);

    // The result: what the last running stage settled (a select only in a chunk of fewer substeps).
    vec4 settled = running >= 4 ? s3.settled : running == 3 ? s2.settled : running == 2 ? s1.settled : s0.settled;
    vec3 settledV = running >= 4 ? s3.velocity : running == 3 ? s2.velocity : running == 2 ? s1.velocity : s0.velocity;
    int i = t - lag;
    // Stage 0 of the next chunk reads x[] and v[] at particles stage 0 here is past.
    if (i > pins && i <= n) writeVelocity(first, i - 1, settledV, lastChunk);
    if (i >= pins && i < n) writeParticle(first, i, settled, lastChunk, written);
    if (t == n + lag) break; // the end tested at the bottom too (strands_raster.comp.glsl says why)
  }
  if (lastChunk)
    tangents[first + n - 1] =
        packUnitVector(strandTangent(written.beforePrevious, written.previous, written.previous, written.fallback));

  // The first stage whose substep needed a reset. A stage after it worked from a substep that
  // is discarded, so only the first counts.
  for (uint s = 0; s < running; ++s) {
    Stage st = s == 0 ? s0 : s == 1 ? s1 : s == 2 ? s2 : s3;
    bool reset = st.teleported || (frame.guards.y != 0.0 && !st.finite);
    if (reset && base + s < firstReset) {
      firstReset = base + s;
      resetByTeleport = st.teleported;
    }
  }
  motion = running >= 4 ? s3.motion : running == 3 ? s2.motion : running == 2 ? s1.motion : s0.motion;
}

// The whole frame, in chunks of kStages substeps (the plan balances them: 5 substeps are 3 + 2).
// Writes positions, velocities and tangents (and, with kStats, the final positions into x[] for
// writeStats), and returns the first substep that needed a reset (frame.substeps if none), with
// whether it was a teleport; `motion` is the last substep's. Each kind of chunk is its own call with
// constant flags, so no chunk carries the memory traffic of another kind.
uint dftlFrame(Strand strand, uint first, uint count, vec3 tangentFallback, out bool resetByTeleport,
               out vec2 motion) {
  uint firstReset = frame.substeps;
  resetByTeleport = false;
  motion = vec2(0.0);
  int n = int(count);
  uint chunks = (frame.substeps + kStages - 1) / kStages;
  if (!kChunked || chunks == 1) {
    sweepChunk(strand, first, n, 0, true, true, tangentFallback, firstReset, resetByTeleport, motion);
  } else {
    sweepChunk(strand, first, n, 0, true, false, tangentFallback, firstReset, resetByTeleport, motion);
    for (uint c = 1; c + 1 < chunks; ++c)
      sweepChunk(strand, first, n, c * kStages, false, false, tangentFallback, firstReset, resetByTeleport, motion);
    sweepChunk(strand, first, n, (chunks - 1) * kStages, false, true, tangentFallback, firstReset, resetByTeleport,
               motion);
  }
  return firstReset;
}
