// GPU simulation set-up and recording.
#include "simulation.h"

#include "unit_vector.h"

#include "../vk/check.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>

namespace hair {
namespace {

std::vector<uint32_t> initialTangents(const StrandSet& set) {
  std::vector<uint32_t> tangents(set.particleCount(), 0);
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 0; i < strand.particleCount; ++i) {
      uint32_t a = strand.firstParticle + (i > 0 ? i - 1 : 0);
      uint32_t b = strand.firstParticle + std::min(i + 1, strand.particleCount - 1);
      glm::vec3 d = glm::vec3(set.positions[b] - set.positions[a]);
      tangents[strand.firstParticle + i] =
          packUnitVector(glm::length(d) > 0 ? glm::normalize(d) : glm::vec3(strand.directionLocal));
    }
  return tangents;
}

vk::Buffer planBuffer(const vk::Context& context, const FramePlan& plan, const char* name) {
  if (!plan.hasBuffer(name)) return vk::Buffer{};
  return vk::createDeviceBuffer(context, plan.bufferBytes(name),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
}

void createPipeline(const vk::Context& context, const FramePlan& plan, Simulation& simulation) {
  VkShaderStageFlags compute = VK_SHADER_STAGE_COMPUTE_BIT;
  std::vector<vk::DescriptorBinding> bindings;
  for (uint32_t binding : {gpu::kBindingPositions, gpu::kBindingVelocities, gpu::kBindingTangents, gpu::kBindingStats,
                           gpu::kBindingLoopProbe})
    bindings.push_back({binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute});
  for (uint32_t binding : {gpu::kBindingPositionsIn, gpu::kBindingVelocitiesIn, gpu::kBindingRestLengths,
                           gpu::kBindingRestPose, gpu::kBindingHeadTransforms, gpu::kBindingStrands})
    bindings.push_back({binding, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, compute});
  if (plan.colliderCount > 0)
    bindings.push_back({gpu::kBindingColliders, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, compute});
  simulation.setLayout = vk::createPushDescriptorLayout(context, bindings);
  simulation.layout = vk::createPipelineLayout(context, simulation.setLayout, compute, sizeof(gpu::FrameParams));
  const PipelinePlan& planned = *plan.pipeline("simulate");
  VkShaderModule shader = vk::loadShader(context, planned.shaders.front());
  vk::SpecConstants constants = specConstants(planned);
  // The device's, not the plan's: the loop probe, and DFTL's stages where a dispatch holds fewer.
  constants.set(gpu::kSpecLoopProbe, simulation.loopProbe.buffer ? 1u : 0u);
  if (simulation.stages > 0) {
    constants.set(gpu::kSpecStages, simulation.stages);
    constants.set(gpu::kSpecChunked, simulation.substepsPerDispatch > simulation.stages ? 1u : 0u);
  }
  simulation.pipeline = vk::createComputePipeline(context, simulation.layout, shader, constants);
  vkDestroyShaderModule(context.device, shader, nullptr);
}

// A specialization constant of the simulate pipeline, as planned (0 where it is absent: "stages",
// DFTL's substeps pipelined through one sweep, is 0 for the PBD solvers).
uint32_t simulateConstant(const FramePlan& plan, const std::string& name) {
  const PipelinePlan* simulate = plan.pipeline("simulate");
  return simulate ? simulate->constant(name).value_or(0u) : 0u;
}

// The loop passes (over every loop, nested or not) that one strand's invocation of simulate.comp
// makes, counted from the shaders' loops: per substep, and once per dispatch. Measured on
// lavapipe (GpuTest.AFrameBeyondTheDevicesLoopLimitIsStillWhole and the runs in the README): a
// loop over the colliders with a constant trip count is unrolled, and so costs no pass, up to 32
// colliders, and not at 33; DFTL's loop over the spheres a particle touches (2 to 16 spheres:
// simulate_dftl.glsl) runs at least once, and is counted as four passes (a particle inside four
// spheres at once) or one per sphere if fewer. Past 32 spheres, each of the crease's scans of them
// (leaveCrease: one, or three where three spheres overlap) counts as much as the collisions'
// (uncounted, the one scan cut the frames with a root jump:
// GpuTest.AFrameBeyondTheDevicesLoopLimitIsStillWhole).
uint64_t colliderLoopPasses(uint64_t colliders) { return colliders > 32 ? colliders : 0; }

uint64_t loopPassesPerSubstep(const FramePlan& plan) {
  uint64_t n = plan.maxParticlesPerStrand, colliders = plan.colliderCount, iterations = plan.iterations;
  uint64_t scan = colliderLoopPasses(colliders);
  uint64_t reset = n; // resetToRestPose, as if every substep reset the strand
  if (!isPbdFamily(plan.solver)) {
    // The sweep (counted whole, as if each substep had its own), and per particle the loop over
    // the spheres it touches (its scans and picks unrolled), or over every sphere past 16, and
    // then over every sphere for a crease.
    uint32_t creaseLevel = simulateConstant(plan, "creases"); // 0, 1 or 2: no scan, one or three
    uint64_t creases = scan * (creaseLevel == 2 ? 3 : creaseLevel);
    uint64_t perParticle = colliders > gpu::kFoundSpheresMax ? scan + creases
                           : colliders > 1                   ? std::min<uint64_t>(colliders, 4)
                                                             : 0;
    return (n + 4) + n * perParticle + reset + 2 + scan;
  }
  // The substep loop, the passes over the strand and the loop over them, and per pass and particle
  // the spheres (swept in the first pass, pushed out of in every one), placed once.
  return 1 + reset + iterations * (n - 1) + iterations + scan * (n * (iterations + 1) + 1);
}

uint64_t loopPassesPerDispatch(const FramePlan& plan) {
  uint64_t n = plan.maxParticlesPerStrand, scan = colliderLoopPasses(plan.colliderCount);
  // Reading the strand (and its bending rest lengths, or after a DFTL reset), writing it, its
  // tangents and its stats (with the spheres), and the spheres placed for them.
  return n * (7 + scan) + scan + 8;
}

} // namespace

vk::Buffer createLoopProbe(const vk::Context& context) {
  if (context.loopPassLimit == 0) return vk::Buffer{};
  vk::Buffer probe = vk::createHostBuffer(context, sizeof(gpu::LoopProbe), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  gpu::LoopProbe initial = {2u, 0u, 0u, 0u};
  std::memcpy(probe.mapped, &initial, sizeof(initial));
  return probe;
}

uint32_t loopProbeCuts(const vk::Buffer& probe) {
  return probe.mapped ? static_cast<const gpu::LoopProbe*>(probe.mapped)->cut : 0u;
}

DispatchSplit dispatchSplit(const vk::Context& context, const FramePlan& plan, std::string& error) {
  DispatchSplit split = {std::max(plan.substeps, 1u), simulateConstant(plan, "stages")};
  if (!plan.simulate || context.loopPassLimit == 0) return split;
  uint64_t budget = context.loopPassLimit / 16 * 15; // a margin for what the count may miss
  uint64_t fixed = loopPassesPerDispatch(plan), perSubstep = loopPassesPerSubstep(plan);
  if (fixed + perSubstep > budget) {
    bool pbd = isPbdFamily(plan.solver);
    error = std::string(solverName(plan.solver)) + " with " +
            (pbd ? std::to_string(plan.iterations) + " iterations, " : std::string()) +
            std::to_string(plan.maxParticlesPerStrand) + " particles per strand and " +
            std::to_string(plan.colliderCount) + (plan.colliderCount == 1 ? " collider" : " colliders") +
            " takes about " + std::to_string(fixed + perSubstep) +
            " loop passes in one strand's shader invocation for a single substep; " + context.deviceName +
            " stops every loop of an invocation after " + std::to_string(context.loopPassLimit) +
            ", which would leave the strands half-stepped (" + std::to_string(budget) +
            " are allowed, a margin for what the count misses): use fewer " + (pbd ? "iterations, " : "") +
            "particles per strand or colliders, or another device";
    return {};
  }
  uint64_t fit = (budget - fixed) / perSubstep; // substeps a dispatch holds, each counted as a sweep of its own
  if (split.stages > 0) {
    // DFTL sweeps every stage whatever a dispatch's substeps (a stage past them costs lavapipe as
    // much as one in use), and a strand reset in the sweep (a root jump, a non-finite value) steps
    // the later substeps again, one at a time: k substeps in sweeps of S stages cost up to
    // ceil(k / S) * S + k - 1 substeps' passes. So a dispatch holds whole sweeps of k <= (fit + 1) / 2
    // substeps, and fewer stages where that is fewer than the plan's.
    uint64_t most = (fit + 1) / 2;
    split.stages = uint32_t(std::min<uint64_t>(split.stages, most));
    fit = most / split.stages * split.stages;
  }
  split.substeps = uint32_t(std::min<uint64_t>(fit, split.substeps));
  return split;
}

Simulation createSimulation(const vk::Context& context, const FramePlan& plan, const StrandSet& set,
                            const std::vector<SphereCollider>& colliders) {
  Simulation simulation;
  simulation.strandCount = set.strandCount();
  simulation.particleCount = set.particleCount();
  simulation.positions = planBuffer(context, plan, "positions");
  simulation.tangents = planBuffer(context, plan, "tangents");
  simulation.velocities = planBuffer(context, plan, "velocities");
  simulation.strands = planBuffer(context, plan, "strands");
  simulation.restLengths = planBuffer(context, plan, "rest_lengths");
  simulation.restPose = planBuffer(context, plan, "rest_pose");
  simulation.headTransforms = planBuffer(context, plan, "head_transforms");
  simulation.maxSubsteps = uint32_t(plan.bufferBytes("head_transforms") / sizeof(glm::mat4));
  std::string unused; // createApp refuses a plan with no substep per dispatch; a test may still step it
  DispatchSplit split = dispatchSplit(context, plan, unused);
  simulation.substepsPerDispatch = std::max(split.substeps, 1u);
  simulation.stages = split.stages; // 0 where the split failed: the plan's stages stand
  simulation.colliders = planBuffer(context, plan, "colliders");
  simulation.stats = planBuffer(context, plan, "stats");
  if (simulation.strands.buffer) {
    vk::uploadBuffer(context, simulation.strands, set.strands.data(), set.strands.size() * sizeof(gpu::Strand));
    vk::uploadBuffer(context, simulation.restLengths, set.restLengths.data(), set.restLengths.size() * sizeof(float));
    vk::uploadBuffer(context, simulation.restPose, set.restPose.data(), set.restPose.size() * sizeof(glm::vec4));
  }
  if (simulation.colliders.buffer) {
    std::vector<glm::vec4> spheres;
    for (const SphereCollider& collider : colliders)
      spheres.push_back(glm::vec4(glm::vec3(collider.centre), float(collider.radiusMeters)));
    vk::uploadBuffer(context, simulation.colliders, spheres.data(), spheres.size() * sizeof(glm::vec4));
  }
  resetSimulation(context, simulation, set);
  if (plan.simulate) {
    simulation.positionsView = vk::createTexelView(context, simulation.positions, VK_FORMAT_R32G32B32A32_SFLOAT);
    simulation.velocitiesView = vk::createTexelView(context, simulation.velocities, VK_FORMAT_R32G32B32A32_SFLOAT);
    simulation.restLengthsView = vk::createTexelView(context, simulation.restLengths, VK_FORMAT_R32_SFLOAT);
    simulation.restPoseView = vk::createTexelView(context, simulation.restPose, VK_FORMAT_R32G32B32A32_SFLOAT);
    simulation.strandsView = vk::createTexelView(context, simulation.strands, VK_FORMAT_R32G32B32A32_UINT);
    simulation.headTransformsView =
        vk::createTexelView(context, simulation.headTransforms, VK_FORMAT_R32G32B32A32_SFLOAT);
    if (simulation.colliders.buffer)
      simulation.collidersView = vk::createTexelView(context, simulation.colliders, VK_FORMAT_R32G32B32A32_SFLOAT);
    simulation.loopProbe = createLoopProbe(context);
    createPipeline(context, plan, simulation);
  }
  return simulation;
}

void destroySimulation(const vk::Context& context, Simulation& simulation) {
  vkDestroyPipeline(context.device, simulation.pipeline, nullptr);
  for (VkBufferView view :
       {simulation.positionsView, simulation.velocitiesView, simulation.restLengthsView, simulation.restPoseView,
        simulation.strandsView, simulation.headTransformsView, simulation.collidersView})
    vkDestroyBufferView(context.device, view, nullptr);
  vkDestroyPipelineLayout(context.device, simulation.layout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, simulation.setLayout, nullptr);
  for (vk::Buffer* buffer : {&simulation.positions, &simulation.velocities, &simulation.tangents, &simulation.strands,
                             &simulation.restLengths, &simulation.restPose, &simulation.headTransforms,
                             &simulation.colliders, &simulation.stats, &simulation.loopProbe})
    if (buffer->buffer) vk::destroyBuffer(context, *buffer);
  simulation = Simulation{};
}

void resetSimulation(const vk::Context& context, const Simulation& simulation, const StrandSet& set) {
  size_t bytes = set.positions.size() * sizeof(glm::vec4);
  std::vector<glm::vec4> zeros(set.positions.size(), glm::vec4(0.0f));
  vk::uploadBuffer(context, simulation.positions, set.positions.data(), bytes);
  if (simulation.velocities.buffer) vk::uploadBuffer(context, simulation.velocities, zeros.data(), bytes);
  std::vector<uint32_t> tangents = initialTangents(set);
  vk::uploadBuffer(context, simulation.tangents, tangents.data(), tangents.size() * sizeof(uint32_t));
}

gpu::FrameParams frameParams(const StepInput& step, uint32_t strandCount, uint32_t substeps) {
  gpu::FrameParams params = {};
  params.gravityDt = glm::vec4(glm::vec3(step.gravity), float(step.dtSeconds));
  params.guards = glm::vec4(float(step.teleportMeters), step.guards ? 1.0f : 0.0f, step.guards ? 1.0f : 0.0f, 0.0f);
  params.damping = float(step.damping);
  params.strandCount = strandCount;
  params.substeps = substeps;
  params.velocityDecay = float(step.velocityDecay);
  params.stretchCompliance = float(step.stretchCompliance);
  params.bendCompliance = float(step.bendCompliance);
  params.relaxation = float(step.relaxation);
  return params;
}

void recordSimulation(VkCommandBuffer cmd, const vk::Context& context, const Simulation& simulation,
                      const std::vector<StepInput>& steps) {
  if (!simulation.pipeline || steps.empty()) return;
  if (steps.size() > simulation.maxSubsteps) {
    std::fprintf(stderr, "recordSimulation: %zu substeps, but the plan made room for %u\n", steps.size(),
                 simulation.maxSubsteps);
    std::abort();
  }
  // The previous frame's step wrote and its draw read the buffers this frame rewrites, and its step
  // read the head transforms updated here.
  vk::memoryBarrier(cmd,
                    VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT |
                        VK_PIPELINE_STAGE_2_GEOMETRY_SHADER_BIT | VK_PIPELINE_STAGE_2_COPY_BIT,
                    VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                    VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_SAMPLED_READ_BIT |
                        VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT | VK_ACCESS_2_TRANSFER_WRITE_BIT);
  std::vector<glm::mat4> transforms;
  for (const StepInput& step : steps)
    transforms.push_back(glm::mat4(step.headTransform));
  vkCmdUpdateBuffer(cmd, simulation.headTransforms.buffer, 0, transforms.size() * sizeof(glm::mat4), transforms.data());
  vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, simulation.pipeline);
  // Buffers the plan left out are bound to a stand-in: the specialized shader never touches them.
  auto info = [&](const vk::Buffer& buffer) {
    return VkDescriptorBufferInfo{buffer.buffer ? buffer.buffer : simulation.positions.buffer, 0, VK_WHOLE_SIZE};
  };
  VkDescriptorBufferInfo buffers[] = {info(simulation.positions), info(simulation.velocities),
                                      info(simulation.tangents), info(simulation.stats), info(simulation.loopProbe)};
  uint32_t bindings[] = {gpu::kBindingPositions, gpu::kBindingVelocities, gpu::kBindingTangents, gpu::kBindingStats,
                         gpu::kBindingLoopProbe};
  VkWriteDescriptorSet writes[12]; // the buffers' and the views'
  uint32_t writeCount = 0;
  for (size_t i = 0; i < std::size(buffers); ++i)
    writes[writeCount++] = vk::storageBufferWrite(bindings[i], &buffers[i]);
  // The colliders' view last: a scene without colliders has neither it nor its binding.
  VkBufferView views[] = {simulation.positionsView, simulation.velocitiesView, simulation.restLengthsView,
                          simulation.restPoseView,  simulation.strandsView,    simulation.headTransformsView,
                          simulation.collidersView};
  uint32_t viewBindings[] = {gpu::kBindingPositionsIn, gpu::kBindingVelocitiesIn, gpu::kBindingRestLengths,
                             gpu::kBindingRestPose,    gpu::kBindingStrands,      gpu::kBindingHeadTransforms,
                             gpu::kBindingColliders};
  for (size_t i = 0; i < std::size(views) - (simulation.collidersView ? 0 : 1); ++i)
    writes[writeCount++] = vk::uniformTexelBufferWrite(viewBindings[i], &views[i]);
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, simulation.layout, 0, writeCount, writes);
  // One dispatch for the whole frame, in which each invocation steps its strand through every
  // substep; or, where the device limits an invocation's loop passes, several in turn, each
  // stepping the strands through the next substepsPerDispatch substeps (the same arithmetic: a
  // substep is the same whichever dispatch it is in).
  uint32_t substeps = uint32_t(steps.size());
  gpu::FrameParams params = frameParams(steps.front(), simulation.strandCount, substeps);
  for (const StepInput& step : steps) { // frameSteps varies only the head transform
    gpu::FrameParams other = frameParams(step, simulation.strandCount, substeps);
    if (std::memcmp(&other, &params, sizeof(params)) != 0 || step.method != steps.front().method) {
      std::fprintf(stderr, "recordSimulation: the substeps of one frame differ in more than the head transform\n");
      std::abort();
    }
  }
  uint32_t perDispatch = std::max(simulation.substepsPerDispatch, 1u);
  for (uint32_t first = 0; first < substeps; first += perDispatch) {
    if (first > 0) // the dispatch before wrote the strands this one reads
      vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                        VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                        VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_SAMPLED_READ_BIT |
                            VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
    params.firstSubstep = first;
    params.substeps = std::min(perDispatch, substeps - first);
    vkCmdPushConstants(cmd, simulation.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    vkCmdDispatch(cmd, vk::groupCount(simulation.strandCount, gpu::kSimulateLocalSize), 1, 1);
  }
  // The renderer's vertex and geometry shaders, or the compute rasterizer, read positions and tangents;
  // the host reads the loop probe after the frame's fence.
  VkPipelineStageFlags2 host = simulation.loopProbe.buffer ? VK_PIPELINE_STAGE_2_HOST_BIT : 0;
  vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_2_GEOMETRY_SHADER_BIT |
                        VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | host,
                    VK_ACCESS_2_SHADER_STORAGE_READ_BIT | (host ? VK_ACCESS_2_HOST_READ_BIT : 0));
}

} // namespace hair
