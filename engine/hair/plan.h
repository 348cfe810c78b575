// The frame plan: from a scene and its assets, what a frame records and what exists on the GPU.
// Only what the scene needs is in it: no collider, no collision code (specialization constant 0)
// and no collider buffer; no head mesh, no mesh pipeline or mesh buffers; the secondary lobe off,
// compiled out of the fragment shader; a static scene, no simulation pass, pipeline or the buffers
// only the simulation reads. Creation code asks the plan for every buffer's size, so what
// `strands plan` prints is what is allocated.
#pragma once
#include "mesh.h"
#include "scene.h"
#include "strands.h"

#include "../vk/pipeline.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hair {

struct BufferPlan {
  std::string name;
  uint64_t bytes = 0;
  bool perParticle = false; // sized by the particle count (for the memory report)
  bool perImage = false;    // sized by the image, not the hair (the compute rasterizer's)
};

struct PipelinePlan {
  std::string name;
  std::vector<std::string> shaders;
  std::vector<std::pair<std::string, uint32_t>> constants; // specialization constants

  std::optional<uint32_t> constant(const std::string& name) const; // nullopt when not specialized
};

struct PassPlan {
  std::string name;                   // "simulation" or "rendering"
  std::vector<std::string> pipelines;
  uint32_t dispatchesPerFrame = 0;    // compute
  uint32_t drawsPerFrame = 0;         // graphics
};

struct FramePlan {
  bool simulate = false;
  SolverMethod solver = SolverMethod::Dftl;
  uint32_t substeps = 0;   // effective: what the guards made of solver.substeps
  uint32_t iterations = 0; // PBD and XPBD
  bool bending = false;    // PBD and XPBD
  bool diagnostics = false; // per-strand stats written and read back
  uint32_t colliderCount = 0;
  bool drawStrands = false;
  HeadShape head = HeadShape::None;
  bool secondaryLobe = false;
  Expansion expansion = Expansion::Geometry; // resolved: Geometry, Vertex or Compute
  uint32_t samples = 1;                       // MSAA of the render targets
  uint32_t loopPassLimit = 0;                 // the device's cap on an invocation's loop passes (vk::Context; 0: none)
  uint32_t strandCount = 0, particleCount = 0, segmentCount = 0, headIndexCount = 0;
  uint32_t maxParticlesPerStrand = 0; // the simulation holds a strand this long in each invocation
  uint32_t maxPinnedPerStrand = 0;    // some strand pins more than its root where this is over 1
  std::vector<PassPlan> passes;
  std::vector<PipelinePlan> pipelines;
  std::vector<BufferPlan> buffers;
  std::vector<BufferPlan> images; // textures and render targets

  bool hasBuffer(const std::string& name) const;
  uint64_t bufferBytes(const std::string& name) const; // 0 when absent
  const PipelinePlan* pipeline(const std::string& name) const; // nullptr when absent
};

// `samples` is the MSAA count the render targets will use; `diagnostics` asks for run-time stats;
// `loopPassLimit` is the device's (vk::Context::loopPassLimit): where it caps an invocation's loop
// passes, the compute rasterizer defers long walks to a pass of its own, which costs a list with
// room for every segment, and elsewhere neither exists.
FramePlan makePlan(const Scene& scene, const StrandSet& strands, const Mesh& headMesh, uint32_t samples,
                   bool diagnostics = false, uint32_t loopPassLimit = 0);

// Whether the frame has no head pass: the compute rasterizer draws the strands and there is no
// head. It then needs no attachment, so its samples are its own, whatever counts the device's
// attachments offer (makePlan's `samples` may be any of 1, 2, 4 and 8).
bool headPassFree(const FramePlan& plan);

// The compute rasterizer's tiles (shared.h kResolveLocalSize pixels square) over an image.
uint64_t tileCount(uint32_t width, uint32_t height);

// A planned pipeline's specialization constants by shader constant_id (shared.h kSpec*).
// Pipelines are created with the constants their plan lists, through this, so what `strands plan`
// prints is what is compiled, but for two that the device decides at creation: the loop probe
// (kSpecLoopProbe, where the device caps loops) and the compute rasterizer's sub-pixel grid
// (kSpecSubpixelBits). A name no shader declares aborts with a message.
vk::SpecConstants specConstants(const PipelinePlan& pipeline);

const char* solverName(SolverMethod method);
nlohmann::json planToJson(const FramePlan& plan);

} // namespace hair
