// The GPU simulation: the storage buffers the step updates in place and the renderer reads, the
// compute pipeline (the collider count is a specialization constant; 0 removes collision), and
// recording of a frame: its substeps in one dispatch, with the barriers around it. What exists
// follows the plan: a static scene has positions and tangents for the renderer and nothing else.
#pragma once
#include "plan.h"
#include "scene.h"
#include "strands.h"

#include "../vk/pipeline.h"
#include "../vk/resources.h"

namespace hair {

struct Simulation {
  vk::Buffer positions;
  vk::Buffer velocities;
  vk::Buffer tangents;
  vk::Buffer strands;
  vk::Buffer restLengths;
  vk::Buffer restPose;
  vk::Buffer headTransforms; // mat4 per substep, updated in the command buffer each frame
  vk::Buffer colliders;
  vk::Buffer stats; // diagnostics
  vk::Buffer loopProbe; // createLoopProbe's, where the device caps an invocation's loop passes
  // Texel views the simulation reads through: every buffer it only reads (shared.h:
  // kBindingPositionsIn, the rest lengths and pose, the strands, the head transforms and the
  // colliders; no colliders, no view). llvmpipe loads a storage buffer a lane at a time.
  VkBufferView positionsView = VK_NULL_HANDLE, velocitiesView = VK_NULL_HANDLE, restLengthsView = VK_NULL_HANDLE,
               restPoseView = VK_NULL_HANDLE, strandsView = VK_NULL_HANDLE, headTransformsView = VK_NULL_HANDLE,
               collidersView = VK_NULL_HANDLE;
  VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  uint32_t strandCount = 0;
  uint32_t particleCount = 0;
  uint32_t maxSubsteps = 0; // the most substeps one recorded frame may have (the head-transform buffer)
  uint32_t substepsPerDispatch = 0; // a frame's substeps go in dispatches of at most this many
  uint32_t stages = 0;              // DFTL: substeps pipelined through each sweep (DispatchSplit); 0 for PBD
};

// The loop probe (shaders/loop_probe.glsl), where the device ends a shader invocation's loops after
// a number of passes (vk::Context::loopPassLimit): a host-visible gpu::LoopProbe in which the shaders
// built with the probe count their invocations that may have been cut short. The simulation and the
// compute rasterizer each have one. An empty buffer on other devices.
vk::Buffer createLoopProbe(const vk::Context& context);
// The invocations counted so far (0 for an empty probe). Read after the work's fence; the work's
// command buffer ends with a barrier that makes the shaders' writes visible to the host.
uint32_t loopProbeCuts(const vk::Buffer& probe);

// How a frame goes into dispatches on this device: all its substeps in one, with the plan's DFTL
// stages, unless the device ends a shader invocation's loops after a number of passes
// (vk::Context::loopPassLimit, llvmpipe), where a dispatch takes as many substeps as an upper bound
// on one strand's loop passes keeps under that, and DFTL (which runs every stage of each sweep)
// whole sweeps of as many stages as fit. `substeps` 0, with the reason, when not even one substep
// fits: the plan would be stepped wrong, so it must be refused.
struct DispatchSplit {
  uint32_t substeps = 0; // at most this many a dispatch
  uint32_t stages = 0;   // DFTL's substeps pipelined through each sweep; 0 for PBD
};
DispatchSplit dispatchSplit(const vk::Context& context, const FramePlan& plan, std::string& error);

Simulation createSimulation(const vk::Context& context, const FramePlan& plan, const StrandSet& set,
                            const std::vector<SphereCollider>& colliders);
void destroySimulation(const vk::Context& context, Simulation& simulation);
// Restores the initial state (positions, zero velocities, tangents along the strands).
void resetSimulation(const vk::Context& context, const Simulation& simulation, const StrandSet& set);

// Records the substeps of one frame as one dispatch: they may differ only in the head transform
// (frameSteps makes them so). Orders it after earlier frames' simulation and drawing, and makes the
// results visible to the renderer's vertex and geometry shaders.
void recordSimulation(VkCommandBuffer cmd, const vk::Context& context, const Simulation& simulation,
                      const std::vector<StepInput>& steps);

// The shader's push constants for a frame of `substeps` steps like `step`.
gpu::FrameParams frameParams(const StepInput& step, uint32_t strandCount, uint32_t substeps);

} // namespace hair
