// Deriving the frame plan. Every optional feature is one `if` on the scene here and nowhere else.
#include "plan.h"

#include "scene_file.h"

#include "textures.h"

#include "shared.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace hair {
namespace {

uint32_t gpuSolver(SolverMethod method) {
  switch (method) {
  case SolverMethod::PbdGaussSeidel: return gpu::kSolverPbdGaussSeidel;
  case SolverMethod::PbdJacobi: return gpu::kSolverPbdJacobi;
  case SolverMethod::Xpbd: return gpu::kSolverXpbd;
  default: return gpu::kSolverDftl; // FTL is DFTL with s_damping = 0
  }
}

bool sceneMoves(const Scene& scene, const StrandSet& strands) {
  bool anyFree = false;
  for (const gpu::Strand& strand : strands.strands)
    anyFree = anyFree || strand.particleCount > 1;
  bool forced = scene.solver.gravity != glm::dvec3(0.0) || scene.motion.kind != AnimationKind::None;
  return scene.solver.simulate && anyFree && forced;
}

void planSimulation(FramePlan& plan, uint32_t creases) {
  uint64_t particles = plan.particleCount;
  plan.buffers.push_back({"velocities", particles * sizeof(glm::vec4), true});
  plan.buffers.push_back({"strands", uint64_t(plan.strandCount) * sizeof(gpu::Strand)});
  plan.buffers.push_back({"rest_lengths", particles * sizeof(float), true});
  plan.buffers.push_back({"rest_pose", particles * sizeof(glm::vec4), true});
  plan.buffers.push_back({"head_transforms", uint64_t(plan.substeps) * sizeof(glm::mat4)});
  bool pbd = isPbdFamily(plan.solver);
  if (plan.colliderCount > 0) plan.buffers.push_back({"colliders", uint64_t(plan.colliderCount) * sizeof(glm::vec4)});
  if (plan.diagnostics) plan.buffers.push_back({"stats", uint64_t(plan.strandCount) * sizeof(gpu::StrandStats)});
  std::vector<std::pair<std::string, uint32_t>> constants = {{"local_size", gpu::kSimulateLocalSize},
                                                             {"solver", uint32_t(gpuSolver(plan.solver))}};
  if (pbd) constants.push_back({"iterations", plan.iterations});
  if (pbd) constants.push_back({"bending", plan.bending ? 1u : 0u});
  if (!pbd) { // DFTL pipelines up to kMaxStages substeps through one sweep of the strand, in chunks
    // as even as they can be (5 substeps: 3 + 2, not 4 + 1: a stage past the frame's last substep
    // costs lavapipe as much as one in use)
    uint32_t substeps = std::max(plan.substeps, 1u);
    uint32_t chunks = (substeps + gpu::kMaxStages - 1) / gpu::kMaxStages;
    uint32_t stages = (substeps + chunks - 1) / chunks;
    constants.push_back({"stages", stages});
    constants.push_back({"chunked", plan.substeps > stages ? 1u : 0u});
  }
  constants.push_back({"stats", plan.diagnostics ? 1u : 0u});
  if (plan.colliderCount > 0) constants.push_back({"collider_count", plan.colliderCount});
  if (!pbd && creases) constants.push_back({"creases", creases});
  constants.push_back({"max_particles", plan.maxParticlesPerStrand});
  if (plan.maxPinnedPerStrand > 1) constants.push_back({"pinned", 1u}); // only such scenes pay for pins' code
  plan.pipelines.push_back({"simulate", {plan.colliderCount > 0 ? "simulate_colliders.comp" : "simulate.comp"}, constants});
  plan.passes.push_back({"simulation", {"simulate"}, 1, 0}); // every substep in one dispatch
}

void planRendering(const Scene& scene, FramePlan& plan, uint32_t samples) {
  PassPlan pass{"rendering", {}, 0, 0};
  if (plan.head == HeadShape::Sphere) {
    plan.pipelines.push_back({"head_sphere", {"head.vert", "head.frag"}, {}});
    pass.pipelines.push_back("head_sphere");
  }
  if (plan.head == HeadShape::Mesh) {
    plan.pipelines.push_back({"head_mesh", {"mesh.vert", "head.frag"}, {}});
    pass.pipelines.push_back("head_mesh");
    plan.buffers.push_back({"mesh_positions", 0}); // sizes filled in by makePlan
    plan.buffers.push_back({"mesh_normals", 0});
    plan.buffers.push_back({"mesh_indices", uint64_t(plan.headIndexCount) * sizeof(uint32_t)});
  }
  uint64_t pixels = uint64_t(scene.width) * scene.height;
  if (plan.drawStrands) {
    std::pair<std::string, uint32_t> lobe = {"secondary_lobe", plan.secondaryLobe ? 1u : 0u};
    if (plan.expansion == Expansion::Compute) {
      // Where the device caps an invocation's loop passes (lavapipe), the raster pass defers the
      // walks that could run past its share to the chunk pass, through a list with room for every
      // segment, 4 bytes each. A device without the cap has neither.
      bool deferWalks = plan.loopPassLimit != 0;
      // With MSAA the head pass renders only the head's area, and the tiles that do not meet it go
      // to a resolve that reads no head sample (renderer.cpp headArea, shared.h TilesHeader).
      // Without a head there is no head pass: every tile goes to the headless resolve, over the
      // background it clears to, and the samples need no attachment the device must offer.
      bool headPass = !headPassFree(plan);
      std::vector<std::string> dispatches = {"strands_raster", "strands_list"};
      if (deferWalks) dispatches.insert(dispatches.begin() + 1, "strands_raster_chunks");
      if (headPass) dispatches.push_back("strands_resolve");
      if (samples > 1 || !headPass) dispatches.push_back("strands_resolve_headless");
      plan.pipelines.push_back({"strands_raster", {"strands_raster.comp"}, {{"samples", samples}}});
      if (deferWalks)
        plan.pipelines.push_back({"strands_raster_chunks", {"strands_raster_chunks.comp"}, {{"samples", samples}}});
      plan.pipelines.push_back({"strands_list", {"strands_list.comp"}, {}});
      if (headPass)
        plan.pipelines.push_back({"strands_resolve",
                                  {samples > 1 ? "strands_resolve.comp" : "strands_resolve_single.comp"},
                                  {{"samples", samples}, lobe}});
      if (samples > 1 || !headPass)
        plan.pipelines.push_back(
            {"strands_resolve_headless", {"strands_resolve_headless.comp"}, {{"samples", samples}, lobe}});
      pass.pipelines.insert(pass.pipelines.end(), dispatches.begin(), dispatches.end());
      pass.dispatchesPerFrame = uint32_t(dispatches.size());
      plan.buffers.push_back({"visibility", pixels * samples * sizeof(uint64_t), false, true});
      uint64_t tiles = tileCount(scene.width, scene.height);
      plan.buffers.push_back({"tiles", (gpu::kTilesHeaderUints + 2 * tiles) * sizeof(uint32_t), false, true});
      if (deferWalks)
        plan.buffers.push_back(
            {"raster_chunks", (gpu::kRasterChunksHeaderUints + uint64_t(plan.segmentCount)) * sizeof(uint32_t)});
    } else {
      std::vector<std::string> shaders = {"strands.vert", "strands.geom", "strands.frag"};
      if (plan.expansion == Expansion::Vertex) shaders = {"strands_quad.vert", "strands.frag"};
      plan.pipelines.push_back({"strands", shaders, {lobe}});
      pass.pipelines.push_back("strands");
    }
    plan.buffers.push_back({"segment_indices", uint64_t(plan.segmentCount) * 2 * sizeof(uint32_t)});
    plan.buffers.push_back({"attributes", uint64_t(plan.particleCount) * sizeof(gpu::ParticleAttributes), true});
    uint64_t texture = uint64_t(kTextureSize) * kTextureSize * 4;
    plan.images.push_back({"strand_texture", texture});
    plan.images.push_back({"base_texture", texture});
  }
  plan.buffers.push_back({"material", sizeof(gpu::Material)});
  pass.drawsPerFrame = uint32_t(pass.pipelines.size()) - pass.dispatchesPerFrame;
  plan.passes.push_back(pass);
  plan.images.push_back({"resolved_color", pixels * 4});
  if (!headPassFree(plan)) {
    if (samples > 1) plan.images.push_back({"msaa_color", pixels * 4 * samples});
    plan.images.push_back({"depth", pixels * 4 * samples});
  }
}

} // namespace

bool headPassFree(const FramePlan& plan) {
  return plan.drawStrands && plan.expansion == Expansion::Compute && plan.head == HeadShape::None;
}

bool FramePlan::hasBuffer(const std::string& name) const {
  for (const BufferPlan& buffer : buffers)
    if (buffer.name == name) return true;
  return false;
}

uint64_t FramePlan::bufferBytes(const std::string& name) const {
  for (const BufferPlan& buffer : buffers)
    if (buffer.name == name) return buffer.bytes;
  return 0;
}

std::optional<uint32_t> PipelinePlan::constant(const std::string& name) const {
  for (const auto& [key, value] : constants)
    if (key == name) return value;
  return std::nullopt;
}

const PipelinePlan* FramePlan::pipeline(const std::string& name) const {
  for (const PipelinePlan& entry : pipelines)
    if (entry.name == name) return &entry;
  return nullptr;
}

uint64_t tileCount(uint32_t width, uint32_t height) {
  const uint64_t size = gpu::kResolveLocalSize;
  return (width + size - 1) / size * ((height + size - 1) / size);
}

namespace {

uint32_t specConstantId(const std::string& name) {
  const std::pair<const char*, uint32_t> ids[] = {{"local_size", gpu::kSpecLocalSize},
                                                  {"collider_count", gpu::kSpecColliderCount},
                                                  {"secondary_lobe", gpu::kSpecSecondaryLobe},
                                                  {"solver", gpu::kSpecSolver},
                                                  {"iterations", gpu::kSpecIterations},
                                                  {"bending", gpu::kSpecBending},
                                                  {"stats", gpu::kSpecStats},
                                                  {"max_particles", gpu::kSpecMaxParticles},
                                                  {"samples", gpu::kSpecSamples},
                                                  {"stages", gpu::kSpecStages},
                                                  {"chunked", gpu::kSpecChunked},
                                                  {"creases", gpu::kSpecCreases},
                                                  {"pinned", gpu::kSpecPinned}};
  for (const auto& [key, id] : ids)
    if (name == key) return id;
  std::fprintf(stderr, "specConstants: the plan names a specialization constant no shader has: %s\n", name.c_str());
  std::abort();
}

} // namespace

vk::SpecConstants specConstants(const PipelinePlan& pipeline) {
  vk::SpecConstants constants;
  for (const auto& [name, value] : pipeline.constants) constants.set(specConstantId(name), value);
  return constants;
}

const char* solverName(SolverMethod method) { return solverNames()[size_t(method)]; }

FramePlan makePlan(const Scene& scene, const StrandSet& strands, const Mesh& headMesh, uint32_t samples,
                   bool diagnostics, uint32_t loopPassLimit) {
  FramePlan plan;
  plan.loopPassLimit = loopPassLimit;
  plan.strandCount = strands.strandCount();
  plan.particleCount = strands.particleCount();
  for (const gpu::Strand& strand : strands.strands) {
    plan.segmentCount += strand.particleCount > 0 ? strand.particleCount - 1 : 0;
    plan.maxParticlesPerStrand = std::max(plan.maxParticlesPerStrand, strand.particleCount);
    plan.maxPinnedPerStrand = std::max(plan.maxPinnedPerStrand, strand.pinnedCount);
  }
  plan.simulate = sceneMoves(scene, strands);
  plan.substeps = plan.simulate ? effectiveSubsteps(scene.solver) : 0;
  plan.solver = scene.solver.method;
  plan.iterations = isPbdFamily(plan.solver) ? scene.solver.iterations : 0;
  plan.bending = isPbdFamily(plan.solver) && scene.solver.bending;
  plan.diagnostics = plan.simulate && diagnostics;
  plan.colliderCount = plan.simulate ? uint32_t(scene.colliders.size()) : 0;
  plan.drawStrands = plan.segmentCount > 0;
  plan.head = scene.head.shape;
  plan.headIndexCount = plan.head == HeadShape::Mesh ? uint32_t(headMesh.indices.size()) : 0;
  plan.secondaryLobe = plan.drawStrands && scene.material.secondaryLobe;
  plan.expansion = scene.expansion == Expansion::Auto ? Expansion::Geometry : scene.expansion;
  plan.samples = samples;

  uint64_t particles = plan.particleCount;
  plan.buffers.push_back({"positions", particles * sizeof(glm::vec4), true});
  plan.buffers.push_back({"tangents", particles * sizeof(uint32_t), true}); // packed unit vectors
  if (plan.simulate) planSimulation(plan, dftlCreases(scene.colliders));
  planRendering(scene, plan, samples);
  for (BufferPlan& buffer : plan.buffers)
    if (buffer.name == "mesh_positions" || buffer.name == "mesh_normals")
      buffer.bytes = uint64_t(headMesh.positions.size()) * sizeof(glm::vec4);
  return plan;
}

nlohmann::json planToJson(const FramePlan& plan) {
  nlohmann::json json;
  json["strands"] = plan.strandCount;
  json["particles"] = plan.particleCount;
  json["segments"] = plan.segmentCount;
  json["max_particles_per_strand"] = plan.maxParticlesPerStrand;
  if (plan.simulate) json["solver"] = {{"method", solverName(plan.solver)}, {"substeps", plan.substeps}};
  if (plan.drawStrands) json["expansion"] = expansionName(plan.expansion);
  json["passes"] = nlohmann::json::array();
  for (const PassPlan& pass : plan.passes) {
    nlohmann::json entry = {{"name", pass.name}, {"pipelines", pass.pipelines}};
    if (pass.name == "simulation")
      entry["dispatches_per_frame"] = pass.dispatchesPerFrame;
    else
      entry["draws_per_frame"] = pass.drawsPerFrame;
    if (pass.name == "rendering" && pass.dispatchesPerFrame > 0)
      entry["dispatches_per_frame"] = pass.dispatchesPerFrame;
    json["passes"].push_back(entry);
  }
  json["pipelines"] = nlohmann::json::array();
  for (const PipelinePlan& pipeline : plan.pipelines) {
    nlohmann::json constants = nlohmann::json::object();
    for (const auto& [name, value] : pipeline.constants)
      constants[name] = value;
    json["pipelines"].push_back({{"name", pipeline.name}, {"shaders", pipeline.shaders}, {"constants", constants}});
  }
  uint64_t total = 0;
  json["buffers"] = nlohmann::json::array();
  for (const BufferPlan& buffer : plan.buffers) {
    json["buffers"].push_back({{"name", buffer.name}, {"bytes", buffer.bytes}});
    total += buffer.bytes;
  }
  json["images"] = nlohmann::json::array();
  for (const BufferPlan& image : plan.images) {
    json["images"].push_back({{"name", image.name}, {"bytes", image.bytes}});
    total += image.bytes;
  }
  json["total_bytes"] = total;
  // Memory per particle (the buffers sized by the particle count) and per strand (the rest:
  // strand descriptors, segment indices, uniforms); images, and the buffers sized by the image,
  // belong to the frame, not the hair.
  uint64_t perParticle = 0, perStrandOrFixed = 0, forTheImage = 0;
  for (const BufferPlan& buffer : plan.buffers)
    (buffer.perParticle ? perParticle : buffer.perImage ? forTheImage : perStrandOrFixed) += buffer.bytes;
  for (const BufferPlan& image : plan.images) forTheImage += image.bytes;
  json["bytes_per_particle"] = plan.particleCount ? double(perParticle) / plan.particleCount : 0.0;
  json["bytes_per_strand_besides_particles"] =
      plan.strandCount ? double(perStrandOrFixed) / plan.strandCount : 0.0;
  json["bytes_for_the_image"] = forTheImage;
  return json;
}

} // namespace hair
