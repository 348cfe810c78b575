// The one definition of everything the C++ side and the shaders both read: buffer structs (std430),
// push-constant blocks, binding numbers, specialization-constant ids and workgroup sizes.
// Every vec3 is carried in a vec4 so std430 and C++ agree without hidden padding.
#ifndef STRANDS_SHARED_H
#define STRANDS_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace gpu {
using vec2 = glm::vec2;
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
using mat4 = glm::mat4;
using uint = uint32_t;
#define SHARED_CONST static constexpr uint32_t
#else
#define SHARED_CONST const uint
#endif

// Workgroup size of the simulation: one invocation per strand (follow-the-leader is sequential
// down a strand), which holds its strand through a frame's substeps. 64 suits NVIDIA and AMD;
// lavapipe runs any size from 8 to 1024 at one speed.
SHARED_CONST kSimulateLocalSize = 64;

// Descriptor bindings of the simulation (set 0, push descriptors).
SHARED_CONST kBindingPositions = 0;  // vec4[particles]: xyz metres, w inverse mass (0 = pinned)
SHARED_CONST kBindingVelocities = 1; // vec4[particles]: xyz stored DFTL velocity m/s, w unused
SHARED_CONST kBindingTangents = 2;   // uint[particles]: unit tangent root to tip, packUnitVector (safe_math.glsl)
SHARED_CONST kBindingStrands = 3;    // Strand[strands] (the simulation reads it as RGBA32UI texels)
SHARED_CONST kBindingRestLengths = 4; // float[particles]: rest length of the segment ending here (texel buffer)
SHARED_CONST kBindingColliders = 5;   // vec4[colliders]: xyz centre in head space, w radius (metres; texel buffer)
SHARED_CONST kBindingRestPose = 6; // vec4[particles]: rest position in head space (resets, bending, pins; texel buffer)
SHARED_CONST kBindingHeadTransforms =
    7;                                // mat4[substeps]: head to simulation space at each substep's end (texel buffer)
SHARED_CONST kBindingStats = 8;       // StrandStats[strands], diagnostics on
// The positions and velocities again, as uniform texel buffers over the same memory, for the
// frame's one read: lavapipe fetches texels with vector gathers but reads storage buffers one lane
// and component at a time (a 50k x 32 frame: 87 -> 81 ms). The writes go through kBindingPositions
// and kBindingVelocities.
SHARED_CONST kBindingPositionsIn = 9;
SHARED_CONST kBindingVelocitiesIn = 10;
SHARED_CONST kBindingLoopProbe = 11; // LoopProbe, on a device that caps an invocation's loop passes (else a stand-in)

// Descriptor bindings of the strand renderer (set 0, push descriptors).
SHARED_CONST kBindingRenderPositions = 0;
SHARED_CONST kBindingRenderTangents = 1;
SHARED_CONST kBindingRenderAttributes = 2; // ParticleAttributes[particles]
SHARED_CONST kBindingMaterial = 3;         // Material (uniform)
SHARED_CONST kBindingStrandTexture = 4;    // RGBA: R noise, G shift1, B shift2, A gloss
SHARED_CONST kBindingBaseTexture = 5;      // RGBA base colour
SHARED_CONST kBindingMeshPositions = 6;    // vec4[vertices]: head mesh, mesh space
SHARED_CONST kBindingMeshNormals = 7;      // vec4[vertices]: head mesh, mesh space
SHARED_CONST kBindingRenderSegments = 8;   // uint[2 * segments]: particle pairs (vertex expansion, compute rasterizer)
// The compute rasterizer's: one 64-bit key per MSAA sample, (depth bits << 32) | segment, the
// nearest kept by atomicMin (all ones: no strand); the head pass's colour and depth samples; and
// the resolved image it writes where strands are.
SHARED_CONST kBindingVisibility = 9;       // uint64_t[width * height * samples], row-major pixels
SHARED_CONST kBindingHeadColor = 10;       // the multisampled colour attachment (sampled)
SHARED_CONST kBindingHeadDepth = 11;       // the depth attachment (sampled)
SHARED_CONST kBindingResolved = 12;        // the RGBA8 resolved image (storage)
SHARED_CONST kBindingVisibilityIn = 13;    // the same keys as a uniform texel buffer (RG32UI; R32UI in the raster)
SHARED_CONST kBindingTiles = 14;           // TilesHeader, then uint[tiles] marks, then uint[tiles] listed tiles
SHARED_CONST kBindingRasterChunks = 15;    // RasterChunksHeader, then uint[segments]: the segments deferred
SHARED_CONST kBindingRasterLoopProbe = 16; // LoopProbe, as the simulation's kBindingLoopProbe

// Workgroup sizes of the compute rasterizer: one invocation per segment, one workgroup that lists
// the marked tiles, then a tile of 8 x 8 pixels.
SHARED_CONST kRasterLocalSize = 64;
SHARED_CONST kListLocalSize = 64;
SHARED_CONST kResolveLocalSize = 8;
// The raster pass's workgroups take the segments' blocks of kRasterLocalSize in an order interleaved
// kRasterInterleave ways (strands_raster.comp.glsl rasterBlock), and its group count is a multiple of it.
SHARED_CONST kRasterInterleave = 16;

// The screen's tiles of kResolveLocalSize pixels square, row-major: the raster pass marks every
// tile a segment may touch, and the resolve runs on the marked tiles only (lavapipe runs a shader's
// every instruction for pixels no strand covers too). Marks and header are cleared every frame.
// The marked tiles that meet DrawParams::headArea are listed first, `nearHead` of them, and go to
// the resolve; the rest, where the head's samples are all the background, to the headless resolve
// (-DHEADLESS), which reads none of them.
struct TilesHeader {
  uint dispatch[3];         // VkDispatchIndirectCommand of the resolve: its tiles (at most 65535), 1, 1
  uint listed;              // marked tiles
  uint headlessDispatch[3]; // that of the headless resolve
  uint nearHead;            // marked tiles that meet the head's area
};
SHARED_CONST kTilesHeaderUints = 8;

// Walks the raster pass defers where the device ends a shader invocation's loops after a number of
// passes (DrawParams::walkBudget, lavapipe): a segment whose walk could run past its share is
// listed, and the chunk pass cuts its walk into boxes of pixels, each walked by an invocation of
// its own. The list has room for every segment, as each is deferred at most once a frame.
struct RasterChunksHeader {
  uint dispatch[3]; // VkDispatchIndirectCommand of the chunk pass: box groups, segments (in rows of 65535 at most)
  uint count;       // segments deferred
};
SHARED_CONST kRasterChunksHeaderUints = 4;

// The loop probe (loop_probe.glsl), where the device ends a shader invocation's loops, silently,
// once it has made a number of loop passes in all (vk::Context::loopPassLimit: llvmpipe). The work
// is planned under that limit from a count of the shaders' loops; the probe checks at run time
// that no invocation reached it. Host-visible; the host sets `passes` to 2 and reads `cut`.
struct LoopProbe {
  uint passes; // the probe loop's trip count, 2: a number the compiler cannot see
  uint cut;    // invocations whose probe loop ran fewer passes: some loop of theirs may have been ended early
  uint pad0;
  uint pad1;
};

// The procedural head sphere: a UV sphere of kHeadStacks x kHeadSlices quads.
SHARED_CONST kHeadStacks = 32;
SHARED_CONST kHeadSlices = 64;

// Specialization constant ids.
SHARED_CONST kSpecLocalSize = 0;       // simulate.comp: local_size_x
SHARED_CONST kSpecColliderCount = 1;   // simulate_colliders.comp: spheres to collide with
SHARED_CONST kSpecSecondaryLobe = 2;   // strands.frag: 1 = the secondary specular lobe is shaded
SHARED_CONST kSpecSolver = 3;          // simulate.comp: kSolver*
SHARED_CONST kSpecIterations = 4;      // simulate.comp: PBD and XPBD iterations per substep
SHARED_CONST kSpecBending = 5;         // simulate.comp: 1 = bending constraints (PBD and XPBD)
SHARED_CONST kSpecStats = 6;           // simulate.comp: 1 = write StrandStats
SHARED_CONST kSpecMaxParticles = 7;    // simulate.comp: the longest strand's particles (array sizes)
SHARED_CONST kSpecSamples = 8;         // strands_raster.comp, strands_resolve.comp: MSAA samples
SHARED_CONST kSpecStages = 9;          // simulate.comp, DFTL: substeps pipelined through one sweep (1 to kMaxStages)
SHARED_CONST kSpecChunked = 10;        // simulate.comp, DFTL: 1 = a frame has more substeps than stages
SHARED_CONST kSpecLoopProbe = 11;      // simulate.comp and the compute rasterizer: 1 = run the loop probe
SHARED_CONST kSpecCreases = 12; // simulate_colliders.comp, DFTL: 1 = two spheres overlap, 2 = three (leaveCrease)
SHARED_CONST kSpecPinned = 13;  // simulate.comp: 1 = some strand pins more particles than its root (Strand)
SHARED_CONST kSpecSubpixelBits = 14;   // the compute rasterizer: the device's subPixelPrecisionBits (its grid)
SHARED_CONST kMaxStages = 4;           // more stages would cost lavapipe compile time for little gain
SHARED_CONST kMaxColliders = 64;       // a scene lists at most this many spheres
SHARED_CONST kFoundSpheresMax = 16;    // DFTL finds the spheres a particle touches up to this many (simulate_dftl.glsl)

struct Strand {
  uint firstParticle;
  uint particleCount;
  uint pinnedCount; // particles 0 .. pinnedCount - 1 ride with the head at their rest pose (inverse mass 0):
                    // the root, and in some .tfx files the next few (at least 1 where particleCount > 0)
  uint pad1;
  vec4 rootLocal;      // xyz: root position in head space (metres)
  vec4 directionLocal; // xyz: unit growth direction at the root in head space
};

// Static per-particle data the renderer needs for texture coordinates and width.
struct ParticleAttributes {
  uint strandIndex;
  float rootDistance; // 0 at the root, 1 at the tip, by rest length
};

// Push constants of one frame of the simulation: what its substeps share. The head transform of
// each substep is in the kBindingHeadTransforms buffer.
struct FrameParams {
  vec4 gravityDt;          // xyz gravity m/s^2, w: substep dt in seconds
  vec4 guards;             // x: teleport distance (m), y: 1 = reset non-finite strands, z: 1 = swept spheres
  float damping;           // DFTL s_damping in [0, 1]
  uint strandCount;
  uint substeps;
  float velocityDecay;     // exp(-damping_per_second * dt): explicit, dt-aware damping
  float stretchCompliance; // XPBD alpha of the distance constraints (m/N)
  float bendCompliance;    // XPBD alpha of the bending constraints (distance to the particle two ahead)
  float relaxation;        // Jacobi over-relaxation
  uint firstSubstep;       // where this dispatch's substeps start in the frame's head transforms
};

// Solvers (specialization constant kSpecSolver).
SHARED_CONST kSolverDftl = 0;        // DFTL; plain FTL is DFTL with damping 0
SHARED_CONST kSolverPbdGaussSeidel = 1;
SHARED_CONST kSolverPbdJacobi = 2;
SHARED_CONST kSolverXpbd = 3;

// Per-strand diagnostics of a frame's last substep, read back a frame later (no stall).
struct StrandStats {
  float maxStretch;     // max |l/l0 - 1|
  float maxPenetration; // metres into any collider (0 when none)
  float kinetic;        // sum of 1/2 m |u|^2 with the realized velocity u (unit mass per free particle)
  float potential;      // sum of -m g.x (relative to the simulation origin)
  float maxSpeed;       // max |u|, realized
  uint nonFinite;       // 1 when the strand was reset for a NaN/Inf in any substep of the frame
  uint teleported;      // 1 when the strand was reset for a root jump in any substep of the frame
  uint penetrating;     // particles inside a collider after the step
};

// Push constants of the strands' passes: DrawParams at offset 0, then 16 bytes of each pass's own
// at kDrawPassOffset, which it pushes before it runs. The passes that make the strands' quads (the
// geometry and vertex shaders' draws, the compute rasterizer's raster pass) read `vec4 headOccluder`
// there, a ball inside the head (xyz centre in world space, w radius; a radius of 0 where there is
// none: renderer.cpp headOccluder, strand_quad.glsl hiddenByHead); the compute rasterizer's list and
// resolve passes read `uvec4 headArea`, the pixels x0, y0 to x1, y1 (exclusive) the head pass rendered.
struct DrawParams {
  mat4 viewProjection;
  vec4 eye;        // xyz world camera position
  vec4 widthCount; // x root width m, y tip width m, z strand count
  uint width;      // the target in pixels (compute rasterizer)
  uint height;
  uint segmentCount;
  uint walkBudget; // compute rasterizer: loop passes an invocation's walks may take (0: no limit)
};
SHARED_CONST kDrawPassOffset = 112; // sizeof(DrawParams)
SHARED_CONST kDrawPushBytes = 128;  // DrawParams and the pass's 16 bytes

// Push constants of the head draw (a procedural sphere; the scale is in the model matrix).
struct HeadDrawParams {
  mat4 viewProjection;
  mat4 model;
};

// The Scheuermann material and light (uniform buffer). Colours are linear RGB in xyz.
struct Material {
  vec4 lightDirection; // xyz unit vector toward the light (world)
  vec4 lightColor;     // xyz colour, w intensity I_light
  vec4 diffuseColor;   // M_diffuse; w: diffuse scale
  vec4 specularColor1; // M_specular1; w: shininess1
  vec4 specularColor2; // M_specular2; w: shininess2
  vec4 params;         // x diffuse bias, y texture repeat along the strand, z ambient, w unused
  vec4 headColor;      // xyz albedo of the head (sphere or mesh)
};

#ifdef __cplusplus
static_assert(sizeof(Strand) == 48, "Strand must match std430");
static_assert(sizeof(ParticleAttributes) == 8, "ParticleAttributes must match std430");
static_assert(sizeof(FrameParams) == 64, "FrameParams must match the push-constant block");
static_assert(sizeof(LoopProbe) == 16, "LoopProbe must match std430");
static_assert(sizeof(StrandStats) == 32, "StrandStats must match std430");
static_assert(sizeof(DrawParams) == kDrawPassOffset, "a pass's own 16 bytes follow DrawParams");
static_assert(kDrawPassOffset + 16 == kDrawPushBytes && kDrawPushBytes <= 128, "the guaranteed 128 bytes");
static_assert(sizeof(HeadDrawParams) <= 128, "HeadDrawParams must fit the guaranteed 128 bytes");
static_assert(sizeof(Material) == 112, "Material must match std140");
} // namespace gpu
#endif

#endif
