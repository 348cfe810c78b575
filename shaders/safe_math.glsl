// Normalization that never produces NaN: degenerate input (coincident particles, T parallel to V)
// returns a caller-chosen fallback direction instead.
vec3 safeNormalize(vec3 v, vec3 fallback) {
  float lengthSquared = dot(v, v);
  return lengthSquared > 1e-24 ? v * inversesqrt(lengthSquared) : fallback;
}

// A unit vector perpendicular to the unit vector n.
vec3 anyPerpendicular(vec3 n) {
  vec3 other = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
  return normalize(cross(n, other));
}

bool isFinite(vec3 v) {
  return !any(isnan(v)) && !any(isinf(v));
}
