// The guards every solver shares, and the per-frame outputs.

// Puts a strand back to its rest pose on the head, at rest.
void resetToRestPose(uint first, uint count) {
  for (uint i = 0; i < count; ++i) {
    positions[first + i].xyz = (step.headTransform * vec4(restPose[first + i].xyz, 1.0)).xyz;
    velocities[first + i].xyz = vec3(0.0);
  }
}

bool strandIsFinite(uint first, uint count) {
  bool finite = true;
  for (uint i = 0; i < count; ++i) {
    vec3 p = positions[first + i].xyz, v = velocities[first + i].xyz;
    finite = finite && !any(isnan(p)) && !any(isinf(p)) && !any(isnan(v)) && !any(isinf(v));
  }
  return finite;
}

void writeTangents(uint first, uint count, vec3 fallback) {
  vec3 previousPosition = positions[first].xyz;
  vec3 current = previousPosition;
  for (uint i = 0; i < count; ++i) {
    vec3 next = positions[first + min(i + 1, count - 1)].xyz;
    vec3 tangent = safeNormalize(next - previousPosition, fallback);
    tangents[first + i] = vec4(tangent, 0.0);
    fallback = tangent;
    previousPosition = current;
    current = next;
  }
}

void writeStats(uint strandIndex, uint first, uint count, vec2 motion, bool nonFinite, bool teleported) {
  StrandStats result;
  result.maxStretch = 0.0;
  result.maxPenetration = 0.0;
  result.potential = 0.0;
  result.penetrating = 0;
  for (uint i = 1; i < count; ++i) {
    vec4 p = positions[first + i];
    float len = distance(p.xyz, positions[first + i - 1].xyz);
    result.maxStretch = max(result.maxStretch, abs(len / restLengths[first + i] - 1.0));
    if (p.w > 0.0) result.potential -= dot(step.gravityDt.xyz, p.xyz) / p.w;
#ifdef COLLIDERS
    float depth = 0.0;
    for (uint c = 0; c < kColliderCount; ++c) {
      vec3 centre = (step.headTransform * vec4(colliders[c].xyz, 1.0)).xyz;
      depth = max(depth, colliders[c].w - distance(p.xyz, centre));
    }
    result.maxPenetration = max(result.maxPenetration, depth);
    result.penetrating += depth > 1e-4 * colliders[0].w ? 1 : 0;
#endif
  }
  result.kinetic = motion.x;
  result.maxSpeed = motion.y;
  result.nonFinite = nonFinite ? 1 : 0;
  result.teleported = teleported ? 1 : 0;
  stats[strandIndex] = result;
}
