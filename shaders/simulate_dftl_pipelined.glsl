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
// same order, so the result is the same bit for bit.
//
// A guard (a root teleport, or a non-finite value with the guards on) needs the strand reset at the
// end of that substep and the later substeps run from the rest pose, which a pipeline that has
// already started them cannot do. The sweep notes the first substep that needed a reset; the caller
// then resets the strand there and runs the substeps after it one at a time (dftlStep).

struct Stage {
  mat4 head;          // this substep's head transform (kPinned: where the pinned particles go)
  vec3 root;          // this substep's root in simulation space
  vec3 direction;     // the sweep's fallback direction: the root's growth direction, then the last segment's
  vec3 leader;        // settled position of the particle before the one in hand
  vec3 leaderOld;     // the leader's position before this substep
  vec4 settled;       // the particle settled this step: xyz position, w rest length
  vec4 settledBefore; // the one settled a step earlier (what the next stage takes)
  vec3 velocity;      // the velocity settled this step: particle i - 1's (i >= 2), the root's (i = 0)
  bool finite;        // every position and velocity it settled is finite
  bool teleported;    // the root jumped more than the teleport distance
  vec2 motion;        // kStats: realized kinetic energy and largest realized speed
};

Stage beginStage(uint stage, mat4 head, Strand strand) {
  Stage st;
  st.head = head;
  st.root = rootPosition(head, strand);
  st.direction = rootGrowthDirection(head, strand);
  st.leader = st.root;
  st.leaderOld = st.root;
  st.settled = vec4(0.0);
  st.settledBefore = vec4(0.0);
  st.velocity = vec3(0.0);
  st.finite = true;
  st.teleported = false;
  st.motion = vec2(0.0);
  placeSpheres(stage, head);
  return st;
}

// One step of a stage: particle i (which may lie outside the strand while the pipeline fills and
// drains; nothing it computes then is used) from its previous-substep position and rest length
// (`before`) and velocity `v`. dftlStep's loop body, from the same pieces, its pins included.
void advanceStage(inout Stage st, uint stage, Strand strand, int i, int count, vec4 before, vec3 v) {
  float dt = frame.gravityDt.w;
  vec3 old = before.xyz;
  float len = before.w;
  vec3 correction; // d_i
  vec3 q = settleParticle(st.leader, old, v, len, st.direction, stage, correction);
  int pins = int(strand.pinnedCount);
  vec3 velocity = leaderVelocity(st.leader, st.leaderOld, i == count ? vec3(0.0) : correction, // d_{n+1} = 0
                                 kPinned && i >= 2 && i - 1 < pins);                           // i - 1 pinned
  bool pinned = kPinned && i >= 1 && i < pins && i < count;
  if (pinned) q = restPoseOnHead(st.head, strand.firstParticle + uint(clamp(i, 0, count - 1)));
  if (i == 0) {
    st.teleported = distance(st.root, old) > frame.guards.x;
    velocity = (st.root - old) / dt;
    q = st.root;
  }
  if (i == 0 || (i >= 2 && i <= count)) st.finite = st.finite && isFinite(velocity);
  if (i >= 1 && i < count) {
    st.finite = st.finite && isFinite(q);
    if (kStats && !pinned) st.motion = addMotion(st.motion, q, old);
    st.direction = safeNormalize(q - st.leader, st.direction);
    st.leaderOld = old;
    st.leader = q;
  }
  st.settledBefore = st.settled;
  st.settled = vec4(q, len);
  st.velocity = velocity;
}

// One sweep through a chunk of substeps, base to base + running - 1 (running <= kStages). The first
// chunk takes the strand from the buffers, later ones from x[] and v[]; the last writes the result
// to the buffers, with the tangents, earlier ones to x[] and v[]. Notes the first substep that
// needed a reset, and leaves the chunk's last substep's motion.
void sweepChunk(Strand strand, uint first, int n, uint base, bool firstChunk, bool lastChunk, vec3 tangentFallback,
                inout uint firstReset, inout bool resetByTeleport, inout vec2 motion) {
  uint running = min(kStages, frame.substeps - base);
  Stage s0 = beginStage(0, substepHead(base), strand), s1 = s0, s2 = s0, s3 = s0;
  if (kStages > 1) s1 = beginStage(1, substepHead(min(base + 1, frame.substeps - 1)), strand);
  if (kStages > 2) s2 = beginStage(2, substepHead(min(base + 2, frame.substeps - 1)), strand);
  if (kStages > 3) s3 = beginStage(3, substepHead(min(base + 3, frame.substeps - 1)), strand);
  int lag = int(running - 1); // the last running stage settles particle t - lag at step t
  vec3 previous = vec3(0.0), beforePrevious = vec3(0.0); // the last two final positions
  vec3 fallback = tangentFallback;
  for (int t = 0; t <= n + lag; ++t) {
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
    advanceStage(s0, 0, strand, t, n, before, velocity);
    if (kStages > 1) advanceStage(s1, 1, strand, t - 1, n, s0.settledBefore, s0.velocity);
    if (kStages > 2) advanceStage(s2, 2, strand, t - 2, n, s1.settledBefore, s1.velocity);
    if (kStages > 3) advanceStage(s3, 3, strand, t - 3, n, s2.settledBefore, s2.velocity);

    // The result: what the last running stage settled (a select only in a chunk of fewer substeps).
    vec4 settled = running >= 4 ? s3.settled : running == 3 ? s2.settled : running == 2 ? s1.settled : s0.settled;
    vec3 settledV = running >= 4 ? s3.velocity : running == 3 ? s2.velocity : running == 2 ? s1.velocity : s0.velocity;
    int i = t - lag;
    int settledVelocity = i == 0 ? 0 : i - 1; // whose velocity `settledV` is, when it is one
    bool hasVelocity = i == 0 || (i >= 2 && i <= n);
    if (!lastChunk) { // stage 0 of the next chunk reads these; stage 0 here is past them
      if (i >= 0 && i < n) x[i].xyz = settled.xyz;
      if (hasVelocity) v[settledVelocity] = settledV;
    } else {
      if (hasVelocity) velocities[first + settledVelocity].xyz = settledV;
      if (i >= 0 && i < n) {
        vec3 p = settled.xyz;
        positions[first + i].xyz = p;
        if (kStats) { // for writeStats: the position with its inverse mass (w, which nothing writes,
          // so the texel view's value is current), and the rest length
          x[i] = vec4(p, texelFetch(positionsIn, int(first) + i).w);
          restLength[i] = settled.w;
        }
        if (i == 0) beforePrevious = p;
        if (i >= 1) { // tangent i - 1, as writeTangents: from particle i - 2 (0 at the root) to i
          vec3 tangent = strandTangent(i >= 2 ? beforePrevious : previous, previous, p, fallback);
          tangents[first + i - 1] = packUnitVector(tangent);
          fallback = tangent;
          beforePrevious = previous;
        }
        previous = p;
      }
    }
    if (t == n + lag) break; // the end tested at the bottom too (strands_raster.comp.glsl says why)
  }
  if (lastChunk) tangents[first + n - 1] = packUnitVector(strandTangent(beforePrevious, previous, previous, fallback));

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
