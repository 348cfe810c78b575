// One corner of a segment's camera-facing quad, shared by the geometry-shader and vertex-shader
// expansions and the compute rasterizer so all three draw the very same quads. Gram-Schmidt
// against the view vector gives the quad normal N = V - T (V.T) and the side B = T x N; when T is
// parallel to V any perpendicular serves as N. `end` 0 is the segment's first particle, `across` 0
// the side at -B. The includer declares `draw` (DrawParams) and includes safe_math.glsl.
struct StrandFrame {
  vec3 tangent;
  vec3 normal;
  vec3 side;
};

StrandFrame strandFrame(vec3 x, vec3 particleTangent, vec3 segmentDirection) {
  StrandFrame frame;
  frame.tangent = safeNormalize(particleTangent, segmentDirection);
  vec3 view = safeNormalize(draw.eye.xyz - x, vec3(0.0, 0.0, 1.0));
  frame.normal = safeNormalize(view - frame.tangent * dot(view, frame.tangent), anyPerpendicular(frame.tangent));
  frame.side = cross(frame.tangent, frame.normal);
  return frame;
}

float strandHalfWidth(float rootDistance) {
  return 0.5 * mix(draw.widthCount.x, draw.widthCount.y, rootDistance);
}

struct QuadCorner {
  vec4 clip;
  vec3 tangent;
  vec3 normal;
  vec3 world;
};

QuadCorner quadCorner(vec3 x, vec3 particleTangent, vec3 segmentDirection, float rootDistance, int across) {
  StrandFrame frame = strandFrame(x, particleTangent, segmentDirection);
  float halfWidth = strandHalfWidth(rootDistance);
  QuadCorner corner;
  corner.tangent = frame.tangent;
  corner.normal = frame.normal;
  corner.world = x + frame.side * (across == 0 ? -halfWidth : halfWidth);
  corner.clip = draw.viewProjection * vec4(corner.world, 1.0);
  return corner;
}
