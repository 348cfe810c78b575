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

// Neither NaN nor infinite: NaN fails every comparison, so one comparison covers both.
bool isFinite(vec3 v) {
  return all(lessThan(abs(v), vec3(uintBitsToFloat(0x7f800000u))));
}

// A unit vector in one uint: the octahedral map (Cigolle et al. 2014, "A Survey of Efficient
// Representations for Independent Unit Vectors") with each coordinate a 16-bit snorm. The angle
// between a unit vector and its round trip is below 1e-4 rad. engine/hair/unit_vector.h is the C++
// twin.
vec2 signNotZero(vec2 v) {
  return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

uint packUnitVector(vec3 n) {
  vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
  if (n.z < 0.0) p = (1.0 - abs(p.yx)) * signNotZero(p);
  return packSnorm2x16(p);
}

vec3 unpackUnitVector(uint packed) {
  vec2 p = unpackSnorm2x16(packed);
  vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
  if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * signNotZero(n.xy);
  return normalize(n);
}
