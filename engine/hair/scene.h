// The scene a run simulates and draws: where the strands come from, the head (drawn, collided with
// through its spheres, and the thing the roots follow), the solver settings, the head's animation,
// the light, the material, the camera and the output size. Units are SI; positions in head space
// unless named otherwise. `defaultScene()` is the slides' scene; scene_file.h reads one from JSON.
#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace hair {

// Scale, then rotate (degrees about x, then y, then z), then translate.
struct Transform {
  double scale = 1.0;
  glm::dvec3 rotateDegrees = {0.0, 0.0, 0.0};
  glm::dvec3 translate = {0.0, 0.0, 0.0};
};
glm::dmat4 transformMatrix(const Transform& transform);

enum class StrandSource { Cap, Mesh, File };

struct StrandSettings {
  StrandSource source = StrandSource::Cap;
  // Cap and mesh emitters: how many strands, how long, and where on the surface they grow (the part
  // within regionAngleDegrees of regionAxis: a cap of the head sphere, or those mesh triangles).
  uint32_t count = 6000;
  uint32_t particlesPerStrand = 16;
  double lengthMeters = 0.24;
  glm::dvec3 regionAxis = {0.0, 0.45, -0.89}; // back from the crown, leaving the face
  double regionAngleDegrees = 72.0;
  uint32_t seed = 1; // mesh emitter
  // Particles pinned at each strand's root end, the root included: they ride with the head at their
  // rest pose (1: the root alone). With a file source, at least this many (a strand shorter than that
  // is pinned whole), more where a .tfx file pins more.
  uint32_t pinned = 1;
  // File source (.tfx or .hair), placed in head space by `transform` (e.g. scale 0.01 for cm).
  std::string file;
  Transform transform;
};

enum class HeadShape { Sphere, Mesh, None };

struct Head {
  HeadShape shape = HeadShape::Sphere;
  double radiusMeters = 0.1; // sphere, centred on the head-space origin
  std::string mesh;          // glTF file, placed by `transform`
  Transform transform;
  glm::dvec3 color = {0.75, 0.58, 0.48};
};

// A sphere the strands collide with, in head space (it moves with the head).
struct SphereCollider {
  glm::dvec3 centre = {0.0, 0.0, 0.0};
  double radiusMeters = 0.102;
};

// How DFTL's sweep leaves the creases of overlapping spheres (shaders/simulate_dftl.glsl,
// leaveCrease): 0 where no two colliders overlap; 1 where two do; 2 where three overlap each other,
// so that where two of them meet may lie inside the third. The plan and the CPU reference both ask.
uint32_t dftlCreases(const std::vector<SphereCollider>& colliders);

enum class SolverMethod { Dftl, Ftl, PbdGaussSeidel, PbdJacobi, Xpbd };

struct Solver {
  bool simulate = true;             // false: a static scene, no simulation pass at all
  SolverMethod method = SolverMethod::Dftl;
  double frameSeconds = 1.0 / 60.0; // fixed time step of one frame
  uint32_t substeps = 4;            // at least; more when a substep would exceed maxSubstepSeconds
  double maxSubstepSeconds = 1.0 / 120.0; // guard: large frame steps (and strong gravity) get more substeps
  double damping = 0.9;             // DFTL s_damping in [0, 1] (FTL: always 0)
  uint32_t iterations = 1;          // PBD and XPBD: constraint passes per substep
  double relaxation = 1.0;          // PBD Jacobi over-relaxation of the averaged corrections
  double stretchCompliance = 0.0;   // XPBD (and PBD) distance-constraint compliance, m/N
  bool bending = false;             // PBD and XPBD: a distance constraint to the particle two ahead
  double bendCompliance = 1e-6;     // its compliance, m/N
  double dampingPerSecond = 0.0;    // explicit, dt-aware velocity damping: v *= exp(-c dt)
  double teleportMeters = 0.25;     // guard: a root that jumps further in one substep resets its strand
  bool guards = true;               // false turns every guard off (to show what each one prevents)
  glm::dvec3 gravity = {0.0, -9.81, 0.0};
};

constexpr uint32_t kMaxSubsteps = 1000;    // per frame, asked for or raised by the guard
constexpr double kMinFrameSeconds = 1e-6; // so that a substep, in float, is never 0 or denormal

// Substeps a frame takes: at least `substeps`, and enough that each is at most maxSubstepSeconds,
// shortened by sqrt(9.81 / |g|) under stronger gravity.
uint32_t effectiveSubsteps(const Solver& solver);

// Empty when effectiveSubsteps keeps every substep within the guard in at most kMaxSubsteps;
// otherwise what the frame would need, for the error that refuses the scene.
std::string substepGuardError(const Solver& solver);

enum class AnimationKind { None, Swing, Keyframes };

struct Keyframe {
  double timeSeconds = 0.0;
  glm::dvec3 translate = {0.0, 0.0, 0.0};
  glm::dvec3 rotateDegrees = {0.0, 0.0, 0.0};
};

// Swing: yaw about +y and a sideways sway, both sinusoidal from the rest pose. Keyframes: linear
// in translation, spherical in rotation, repeating after the last key when `loop` is set.
struct HeadMotion {
  AnimationKind kind = AnimationKind::Swing;
  glm::dvec3 offset = {0.0, 0.0, 0.0}; // world position of the head's rest pose (e.g. 10 km out)
  double yawAmplitudeDegrees = 30.0;
  double swayAmplitudeMeters = 0.04;
  double frequencyHz = 0.6;
  std::vector<Keyframe> keyframes;
  bool loop = true;
};

struct Light {
  glm::dvec3 direction = {0.45, 0.75, 0.3}; // toward the light, world space (normalized on use)
  glm::dvec3 color = {1.0, 0.97, 0.92};
  double intensity = 1.1;
  double ambient = 0.12; // the head's only: the hair shader is the slides' model exactly
};

struct MaterialSettings {
  // Scheuermann, slides' version (docs/SHADING.md).
  double diffuseScale = 0.75;
  double diffuseBias = 0.25;
  glm::dvec3 diffuseColor = {0.9, 0.9, 0.9};
  glm::dvec3 specularColor1 = {2.4, 2.3, 2.2}; // primary, white-ish (it scales the base, as in the slides)
  double shininess1 = 90.0;
  bool secondaryLobe = true; // false compiles the secondary lobe out of the fragment shader
  glm::dvec3 specularColor2 = {2.0, 1.5, 1.0}; // secondary, tinted
  double shininess2 = 22.0;
  // How the packed texture is filled: the per-lobe shift (in [-1, 1] after the remap) and jitter.
  double primaryShift = 0.12;
  double secondaryShift = -0.12;
  double shiftJitter = 0.08;
  uint32_t textureSeed = 1;
  double textureRepeat = 1.0; // along the strand
  glm::dvec3 baseColor = {0.36, 0.22, 0.12};
  double rootWidthMeters = 0.0011;
  double tipWidthMeters = 0.0006;
};

struct Camera {
  glm::dvec3 eye = {0.62, 0.06, -0.16};
  glm::dvec3 target = {0.0, -0.09, 0.0};
  double fovYDegrees = 40.0;
  double nearMeters = 0.01;
  double farMeters = 10.0;
};

// How segments become pixels: camera-facing quads from a geometry shader, or from six vertices per
// segment in the vertex shader (the same triangles), through fixed-function rasterization; or the
// same quads rasterized by compute shaders into a visibility buffer of MSAA samples (needs 64-bit
// buffer atomics). Auto picks what `strands bench --sweep` measured faster (samples/strands/app.cpp
// has the figures).
enum class Expansion { Auto, Geometry, Vertex, Compute };

struct Scene {
  StrandSettings strands;
  Head head;
  std::vector<SphereCollider> colliders = {SphereCollider{}};
  Solver solver;
  HeadMotion motion;
  Light light;
  MaterialSettings material;
  Camera camera;
  uint32_t width = 1280;
  uint32_t height = 720;
  Expansion expansion = Expansion::Auto;
  uint32_t msaa = 4; // samples asked for; the device's highest count at most this is used
  std::string directory; // where the scene file was; relative asset paths start here
  std::string file;      // the scene file's name, which its errors start with ("" for a scene made in code)
};

Scene defaultScene();

// Head space to world at `timeSeconds`.
glm::dmat4 headTransform(const Scene& scene, double timeSeconds);

// The simulation happens relative to the head's rest position (motion.offset), so that a head
// kilometres from the world origin keeps float precision: simulation space = world - origin.
glm::dvec3 simulationOrigin(const Scene& scene);
// Head space to simulation space at `timeSeconds`.
glm::dmat4 simulationTransform(const Scene& scene, double timeSeconds);

// Everything one substep needs; the GPU receives it in float, the CPU reference in double.
struct StepInput {
  SolverMethod method;
  glm::dmat4 headTransform; // head space to simulation space at the end of the substep
  glm::dvec3 gravity;
  double dtSeconds;
  double damping;           // DFTL's s (0 for FTL)
  double velocityDecay;     // exp(-dampingPerSecond * dt)
  double stretchCompliance;
  double bendCompliance;
  double relaxation;
  double teleportMeters;
  uint32_t iterations;
  bool bending;
  bool guards;              // teleport and non-finite resets, swept spheres
  bool writeTangents;
};

// The substeps of one frame, from time frameIndex * frameSeconds. With `moveHead` false the head
// holds that pose through the frame (the view's animation toggle).
std::vector<StepInput> frameSteps(const Scene& scene, uint64_t frameIndex, bool moveHead = true);

// PBD Gauss-Seidel, PBD Jacobi and XPBD: the solvers that project constraints iteratively.
bool isPbdFamily(SolverMethod method);

} // namespace hair
