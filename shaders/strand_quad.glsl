// One corner of a segment's camera-facing quad, shared by the geometry-shader and vertex-shader
// expansions and the compute rasterizer so all three draw the very same quads. Gram-Schmidt
// against the view vector gives the quad normal N = V - T (V.T) and the side B = T x N; when T is
// parallel to V any perpendicular serves as N. `end` 0 is the segment's first particle, `across` 0
// the side at -B. The includer declares `draw` (DrawParams) and includes safe_math.glsl.
// hiddenByHead culls the segments the head hides, for the three.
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

// Whether the head hides the whole quad of the segment from x0 to x1, so that it need not be drawn:
// whether both ends, each with a margin of the widest half width, lie in the shadow that `occluder`
// (xyz centre, w radius; 0: none), a ball inside the head, casts from the eye. That shadow is the
// part of the cone from the eye that grazes the ball beyond the plane of the circle where it grazes
// it, every point of which the ball hides; it is convex, so the quad, within that margin of the
// segment, lies in it too, and at every sample it covers the head is nearer, where depth testing
// (or the resolve) keeps the head. Exact, then: the image is the same without it.
bool hiddenByHead(vec4 occluder, vec3 x0, vec3 x1) {
  vec3 toCentre = occluder.xyz - draw.eye.xyz;
  float distance = length(toCentre), radius = occluder.w;
  if (!(radius > 0.0 && distance > radius)) return false; // no occluder, or the eye inside it
  vec3 axis = toCentre / distance;
  float sine = radius / distance, cosine = sqrt(1.0 - sine * sine);
  float plane = distance * cosine * cosine; // the grazing circle's plane, along the axis
  float margin = 0.5 * max(draw.widthCount.x, draw.widthCount.y);
  bool hidden = true;
  for (int end = 0; end < 2; ++end) {
    vec3 p = (end == 0 ? x0 : x1) - draw.eye.xyz;
    float along = dot(p, axis), across = sqrt(max(dot(p, p) - along * along, 0.0));
    // Its distances inside the plane and inside the cone (sin(alpha - beta) times |p|, alpha the
    // cone's half angle and beta p's angle from the axis).
    hidden = hidden && along - plane >= margin && sine * along - cosine * across >= margin;
  }
  return hidden;
}
