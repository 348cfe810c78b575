// The scene a run simulates and draws: the strand emitter, the head sphere (drawn, collided with,
// and the thing the roots follow), the solver settings, the head's animation, the material and
// light, the camera and the output size. Units are SI. `defaultScene()` is the slides' scene.
#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace hair {

// Strands grown from a cap of the head sphere: the part within capAngleDegrees of `axis`.
struct CapEmitter {
  uint32_t strandCount = 6000;
  uint32_t particlesPerStrand = 16;
  double lengthMeters = 0.24;
  double capAngleDegrees = 72.0;
  glm::dvec3 axis = {0.0, 0.45, -0.89}; // head space; back from the crown, leaving the face
};

struct HeadSphere {
  double radiusMeters = 0.1;            // centred on the head-space origin
  double collisionMarginMeters = 0.002; // the collider is this much larger than the drawn sphere
  bool collide = true;
};

struct Solver {
  double frameSeconds = 1.0 / 60.0; // fixed time step of one frame
  uint32_t substeps = 4;
  double damping = 0.9;             // DFTL s_damping in [0, 1]; 0 is plain FTL
  glm::dvec3 gravity = {0.0, -9.81, 0.0};
};

// The head swings: yaw about +y and a sideways sway, both sinusoidal, starting at rest pose.
struct HeadMotion {
  bool animate = true;
  double yawAmplitudeRadians = 0.5;
  double swayAmplitudeMeters = 0.04;
  double frequencyHz = 0.6;
};

struct MaterialSettings {
  // Scheuermann, slides' version (docs/SHADING.md).
  double diffuseScale = 0.75;
  double diffuseBias = 0.25;
  glm::dvec3 diffuseColor = {0.9, 0.9, 0.9};
  glm::dvec3 specularColor1 = {2.4, 2.3, 2.2}; // primary, white-ish (scales base, as in the slides)
  double shininess1 = 90.0;
  glm::dvec3 specularColor2 = {2.0, 1.5, 1.0}; // secondary, tinted
  double shininess2 = 22.0;
  // How the packed texture is filled: the per-lobe shift (in [-1, 1] after the remap) and jitter.
  double primaryShift = 0.12;
  double secondaryShift = -0.12;
  double shiftJitter = 0.08;
  uint32_t textureSeed = 1;
  double textureRepeat = 1.0; // along the strand
  glm::dvec3 baseColor = {0.36, 0.22, 0.12};
  glm::dvec3 headColor = {0.75, 0.58, 0.48};
  double rootWidthMeters = 0.0011;
  double tipWidthMeters = 0.0006;
  // The light: a direction toward it, its colour and intensity, and a small ambient term.
  glm::dvec3 lightDirection = {0.45, 0.75, 0.3};
  glm::dvec3 lightColor = {1.0, 0.97, 0.92};
  double lightIntensity = 1.1;
  double ambient = 0.12;
};

struct Camera {
  glm::dvec3 eye = {0.62, 0.06, -0.16};
  glm::dvec3 target = {0.0, -0.09, 0.0};
  double fovYDegrees = 40.0;
  double nearMeters = 0.01;
  double farMeters = 10.0;
};

struct Scene {
  CapEmitter emitter;
  HeadSphere head;
  Solver solver;
  HeadMotion motion;
  MaterialSettings material;
  Camera camera;
  uint32_t width = 1280;
  uint32_t height = 720;
};

Scene defaultScene();

// Head space to world at `timeSeconds`.
glm::dmat4 headTransform(const Scene& scene, double timeSeconds);

// Everything one substep needs; the GPU receives it in float, the CPU reference in double.
struct StepInput {
  glm::dmat4 headTransform; // at the end of the substep
  glm::dvec3 gravity;
  double dtSeconds;
  glm::dvec3 colliderCentre;
  double colliderRadius;
  double damping;
  bool writeTangents;
};

// The substeps of one frame, from time frameIndex * frameSeconds. With `moveHead` false the head
// holds that pose through the frame (the view's animation toggle).
std::vector<StepInput> frameSteps(const Scene& scene, uint64_t frameIndex, bool moveHead = true);

} // namespace hair
