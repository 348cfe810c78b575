// The guards every solver shares, and the per-frame outputs.

// Puts the strand back to its rest pose on the head, at rest.
void resetToRestPose(uint first, uint count, mat4 head) {
  for (uint i = 0; i < count; ++i) {
    x[i].xyz = restPoseOnHead(head, first + i);
    v[i] = vec3(0.0);
    if (i + 1u >= count) break;
  }
}

void writeTangents(uint first, uint count, vec3 fallback) {
  vec3 previousPosition = x[0].xyz;
  vec3 current = previousPosition;
  for (uint i = 0; i < count; ++i) {
    vec3 next = x[min(i + 1, count - 1)].xyz;
    vec3 tangent = strandTangent(previousPosition, current, next, fallback);
    tangents[first + i] = packUnitVector(tangent);
    fallback = tangent;
    previousPosition = current;
    current = next;
    if (i + 1u >= count) break;
  }
}

void writeStats(uint strandIndex, uint first, uint count, vec2 motion, bool nonFinite, bool teleported) {
  StrandStats result;
  result.maxStretch = 0.0;
  result.maxPenetration = 0.0;
  result.potential = 0.0;
  result.penetrating = 0;
  for (uint i = 1; i < count; ++i) {
    vec4 p = x[i];
    float len = distance(p.xyz, x[i - 1].xyz);
    result.maxStretch = max(result.maxStretch, abs(len / restLength[i] - 1.0));
    if (p.w > 0.0) result.potential -= dot(frame.gravityDt.xyz, p.xyz) / p.w;
#ifdef COLLIDERS
    float depth = 0.0;
    for (uint c = 0; c < kColliderCount; ++c) depth = max(depth, spheres[0][c].w - distance(p.xyz, spheres[0][c].xyz));
    result.maxPenetration = max(result.maxPenetration, depth);
    result.penetrating += depth > 1e-4 * spheres[0][0].w ? 1 : 0;
#endif
    if (i + 1u >= count) break;
  }
  result.kinetic = motion.x;
  result.maxSpeed = motion.y;
  // A reset in any substep of the frame counts, also in an earlier dispatch of it (recordSimulation).
  bool later = frame.firstSubstep > 0u;
  result.nonFinite = nonFinite || (later && stats[strandIndex].nonFinite != 0) ? 1 : 0;
  result.teleported = teleported || (later && stats[strandIndex].teleported != 0) ? 1 : 0;
  stats[strandIndex] = result;
}
