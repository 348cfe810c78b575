// Application set-up and the frame loop.
#include "app.h"

#include "hair/reference.h"
#include "vk/check.h"
#include "vk/resources.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace app {
namespace {

void createFrames(App& app) {
  for (PerFrame& frame : app.frames) {
    VkCommandBuffer buffers[2];
    VkCommandBufferAllocateInfo allocateInfo = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocateInfo.commandPool = app.context.commandPool;
    allocateInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocateInfo.commandBufferCount = 2;
    VK_CHECK(vkAllocateCommandBuffers(app.context.device, &allocateInfo, buffers));
    frame.simulate = buffers[0];
    frame.render = buffers[1];
    VkFenceCreateInfo fenceInfo = {VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    fenceInfo.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VK_CHECK(vkCreateFence(app.context.device, &fenceInfo, nullptr, &frame.fence));
    frame.timestamps = vk::createTimestampPool(app.context, 4 + hair::kMostRenderingParts - 1);
    if (app.simulation.stats.buffer)
      frame.statsReadback =
          vk::createHostBuffer(app.context, app.simulation.stats.size, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  }
}

FrameDiagnostics summarize(const App& app, const PerFrame& frame) {
  FrameDiagnostics result;
  result.valid = true;
  const gpu::StrandStats* stats = static_cast<const gpu::StrandStats*>(frame.statsReadback.mapped);
  result.energy = app.energyFloor;
  for (uint32_t i = 0; i < app.assets.strands.strandCount(); ++i) {
    result.maxStretch = std::max(result.maxStretch, double(stats[i].maxStretch));
    result.maxPenetration = std::max(result.maxPenetration, double(stats[i].maxPenetration));
    result.penetrating += stats[i].penetrating;
    result.energy += double(stats[i].kinetic) + double(stats[i].potential);
    result.maxSpeed = std::max(result.maxSpeed, double(stats[i].maxSpeed));
    result.nonFiniteResets += stats[i].nonFinite;
    result.teleportResets += stats[i].teleported;
  }
  return result;
}

double energyFloor(const hair::Scene& scene, const hair::StrandSet& set) {
  double floor = 0.0, gravity = glm::length(scene.solver.gravity);
  for (const gpu::Strand& strand : set.strands) {
    double along = 0.0;
    for (uint32_t i = 1; i < strand.particleCount; ++i) {
      along += set.restLengths[strand.firstParticle + i];
      float w = set.positions[strand.firstParticle + i].w;
      if (w > 0.0f) floor += gravity * along / w;
    }
  }
  return floor;
}

void collectTimes(App& app, PerFrame& frame) {
  if (!frame.pending) return;
  uint32_t parts = frame.rendered ? uint32_t(hair::renderingParts(app.renderer).size()) : 0u;
  // The simulation's two, the rendering's two, then one after each of its parts but the last.
  std::vector<double> ms = vk::readTimestampsMs(app.context, frame.timestamps, 4 + std::max(parts, 1u) - 1);
  FrameTimes times;
  times.simulationMs = frame.simulated ? ms[1] - ms[0] : -1.0;
  times.renderingMs = frame.rendered ? ms[3] - ms[2] : -1.0;
  for (uint32_t i = 0; i < parts; ++i) // from the rendering's start, through each part's end, to its end
    times.renderingPartsMs.push_back((i + 1 < parts ? ms[4 + i] : ms[3]) - (i > 0 ? ms[4 + i - 1] : ms[2]));
  if (frame.simulated && frame.statsReadback.buffer) times.diagnostics = summarize(app, frame);
  app.times.push_back(times);
  frame.pending = false;
}

void beginCommands(VkCommandBuffer cmd) {
  VK_CHECK(vkResetCommandBuffer(cmd, 0));
  VkCommandBufferBeginInfo info = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  info.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(cmd, &info));
}

void submit(const App& app, VkCommandBuffer cmd, VkSemaphore wait, VkSemaphore signal, VkFence fence) {
  VkCommandBufferSubmitInfo commandInfo = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
  commandInfo.commandBuffer = cmd;
  VkSemaphoreSubmitInfo waitInfo = {VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
  waitInfo.semaphore = wait;
  waitInfo.stageMask = VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT;
  VkSemaphoreSubmitInfo signalInfo = {VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
  signalInfo.semaphore = signal;
  signalInfo.stageMask = VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT;
  VkSubmitInfo2 info = {VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
  info.waitSemaphoreInfoCount = wait ? 1 : 0;
  info.pWaitSemaphoreInfos = &waitInfo;
  info.signalSemaphoreInfoCount = signal ? 1 : 0;
  info.pSignalSemaphoreInfos = &signalInfo;
  info.commandBufferInfoCount = 1;
  info.pCommandBufferInfos = &commandInfo;
  VK_CHECK(vkQueueSubmit2(app.context.queue, 1, &info, fence));
}

// Copies the rendered image into the swapchain image and readies it for presentation.
void recordPresentBlit(VkCommandBuffer cmd, const App& app, const FrameRequest& request) {
  const vk::Image& source = app.renderer.target.resolved;
  // The acquire semaphore wait covers the presentation engine's read; take the image for writing.
  vk::imageBarrier(cmd, request.presentImage, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_NONE,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
  VkImageBlit region = {};
  region.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.srcOffsets[1] = {int32_t(source.extent.width), int32_t(source.extent.height), 1};
  region.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.dstOffsets[1] = {int32_t(request.presentExtent.width), int32_t(request.presentExtent.height), 1};
  vkCmdBlitImage(cmd, source.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, request.presentImage,
                 VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region, VK_FILTER_LINEAR);
  // Presentation reads the image after the signal semaphore.
  vk::imageBarrier(cmd, request.presentImage, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                   VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                   VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_NONE);
}

} // namespace

bool fitsDevice(const vk::Context& context, const hair::FramePlan& plan, std::string& error) {
  VkDeviceSize heap = 0;
  for (uint32_t i = 0; i < context.memory.memoryHeapCount; ++i)
    if (context.memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      heap = std::max(heap, context.memory.memoryHeaps[i].size);
  uint64_t total = 0;
  for (const hair::BufferPlan& buffer : plan.buffers) {
    total += buffer.bytes;
    if (buffer.bytes > context.properties.limits.maxStorageBufferRange) {
      error = "the scene's " + buffer.name + " buffer needs " + std::to_string(buffer.bytes) +
              " bytes, more than the device's largest storage buffer (" +
              std::to_string(context.properties.limits.maxStorageBufferRange) + " bytes)";
      return false;
    }
  }
  // The simulation and the compute rasterizer read through texel views: `what` needs `count` texels.
  uint64_t texels = context.properties.limits.maxTexelBufferElements;
  auto pastTexels = [&](bool reads, uint64_t count, const std::string& what) {
    if (!reads || count <= texels) return false;
    error = what + ", more than the device's largest texel buffer (" + std::to_string(texels) + " elements)";
    return true;
  };
  bool compute = plan.drawStrands && plan.expansion == hair::Expansion::Compute;
  uint64_t words = plan.bufferBytes("visibility") / 4; // the raster pass reads it a 32-bit word a texel
  uint64_t recordTexels = uint64_t(plan.strandCount) * (sizeof(gpu::Strand) / 16); // RGBA32UI
  if (pastTexels(compute, words, "the scene's visibility buffer has " + std::to_string(words) + " 32-bit words") ||
      pastTexels(plan.simulate || compute, plan.particleCount,
                 "the scene has " + std::to_string(plan.particleCount) + " particles") ||
      pastTexels(plan.simulate, recordTexels,
                 "the scene has " + std::to_string(plan.strandCount) + " strands, " + std::to_string(recordTexels) +
                     " texels of strand records"))
    return false;
  // The simulation dispatches one invocation per strand, in one row of workgroups.
  uint64_t groups = (uint64_t(plan.strandCount) + gpu::kSimulateLocalSize - 1) / gpu::kSimulateLocalSize;
  if (plan.simulate && groups > context.properties.limits.maxComputeWorkGroupCount[0]) {
    error = "the scene has " + std::to_string(plan.strandCount) + " strands, " + std::to_string(groups) +
            " workgroups of " + std::to_string(gpu::kSimulateLocalSize) + ", more than the device dispatches at once (" +
            std::to_string(context.properties.limits.maxComputeWorkGroupCount[0]) + ")";
    return false;
  }
  for (const hair::BufferPlan& image : plan.images)
    total += image.bytes;
  if (total > heap / 10 * 9) {
    error = "the scene needs " + std::to_string(total >> 20) + " MiB of GPU memory, more than 90% of the device's " +
            std::to_string(heap >> 20) + " MiB";
    return false;
  }
  return true;
}

Created createApp(App& app, const AppOptions& options, std::string& error) {
  app.scene = options.scene;
  if (!hair::loadSceneAssets(app.scene, app.assets, error)) return Created::BadInput; // before any device
  if (!vk::createInstance(app.context, options.context, error)) return Created::Failed;
  VkSurfaceKHR surface = options.createSurface ? options.createSurface(app.context.instance) : VK_NULL_HANDLE;
  if (options.createSurface && !surface) {
    error = "cannot create a window surface";
    return Created::Failed;
  }
  app.surface = surface;
  if (!vk::createDevice(app.context, options.context, surface, error))
    return options.context.deviceIndex >= 0 ? Created::BadInput : Created::Failed;
  // Auto: what `strands bench --sweep` measured faster (it times all three). On lavapipe the
  // compute rasterizer wins by far (figures in the README); no GPU has been measured yet, so GPUs
  // keep the geometry shader, as does a scene whose compute plan would not fit the device (its
  // visibility buffer holds 8 bytes per sample).
  // The device's highest sample count up to the scene's, for the attachments; a frame with none
  // (hair::headPassFree) takes the scene's own.
  auto plan = [&](hair::Expansion expansion) {
    app.scene.expansion = expansion;
    auto planned = [&](uint32_t samples) {
      return hair::makePlan(app.scene, app.assets.strands, app.assets.headMesh, samples, options.diagnostics,
                            app.context.loopPassLimit);
    };
    app.plan = planned(vk::samplesAtMost(app.context, app.scene.msaa));
    if (hair::headPassFree(app.plan)) app.plan = planned(app.scene.msaa);
  };
  bool cpu = app.context.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  if (app.scene.expansion == hair::Expansion::Auto) {
    plan(cpu && app.context.bufferInt64Atomics ? hair::Expansion::Compute : hair::Expansion::Geometry);
    std::string unused;
    if (app.scene.expansion == hair::Expansion::Compute && !fitsDevice(app.context, app.plan, unused))
      plan(hair::Expansion::Geometry);
  } else {
    plan(app.scene.expansion);
  }
  if (app.scene.expansion == hair::Expansion::Compute && !app.context.bufferInt64Atomics) {
    error = "expansion compute needs 64-bit buffer atomics (shaderInt64 and shaderBufferInt64Atomics), which " +
            app.context.deviceName + " does not offer; use geometry or vertex";
    return Created::BadInput;
  }
  app.energyFloor = energyFloor(app.scene, app.assets.strands);
  if (!fitsDevice(app.context, app.plan, error)) return Created::BadInput;
  if (hair::dispatchSplit(app.context, app.plan, error).substeps == 0) return Created::BadInput;
  app.simulation = hair::createSimulation(app.context, app.plan, app.assets.strands, app.scene.colliders);
  app.renderer =
      hair::createRenderer(app.context, app.plan, app.assets.strands, app.assets.headMesh, app.scene, app.simulation);
  createFrames(app);
  return Created::Ok;
}

void destroyApp(App& app) {
  if (app.context.device) {
    VK_CHECK(vkDeviceWaitIdle(app.context.device));
    for (PerFrame& frame : app.frames) {
      vkDestroyFence(app.context.device, frame.fence, nullptr);
      if (frame.timestamps.pool) vk::destroyTimestampPool(app.context, frame.timestamps);
      if (frame.statsReadback.buffer) vk::destroyBuffer(app.context, frame.statsReadback);
    }
    hair::destroyRenderer(app.context, app.renderer); // both accept what a failed start left empty
    hair::destroySimulation(app.context, app.simulation);
  }
  if (app.surface) vkDestroySurfaceKHR(app.context.instance, app.surface, nullptr);
  vk::destroyContext(app.context);
}

PerFrame& nextFrame(App& app) {
  PerFrame& frame = app.frames[app.frameCount % kFramesInFlight];
  VK_CHECK(vkWaitForFences(app.context.device, 1, &frame.fence, VK_TRUE, UINT64_MAX));
  collectTimes(app, frame);
  return frame;
}

void submitFrame(App& app, PerFrame& frame, const FrameRequest& request) {
  VK_CHECK(vkResetFences(app.context.device, 1, &frame.fence));
  beginCommands(frame.simulate);
  vk::resetTimestamps(frame.simulate, frame.timestamps);
  vk::writeTimestamp(frame.simulate, frame.timestamps, 0, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  if (request.simulate && app.plan.simulate) {
    hair::recordSimulation(frame.simulate, app.context, app.simulation,
                           hair::frameSteps(app.scene, app.headFrames, request.moveHead));
    if (frame.statsReadback.buffer) { // read after this frame's fence: no stall
      vk::bufferBarrier(frame.simulate, app.simulation.stats.buffer, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                        VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                        VK_ACCESS_2_TRANSFER_READ_BIT);
      VkBufferCopy region = {0, 0, app.simulation.stats.size};
      vkCmdCopyBuffer(frame.simulate, app.simulation.stats.buffer, frame.statsReadback.buffer, 1, &region);
      vk::memoryBarrier(frame.simulate, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                        VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
    }
    ++app.simulatedFrames;
    if (request.moveHead) ++app.headFrames;
  }
  vk::writeTimestamp(frame.simulate, frame.timestamps, 1, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  VK_CHECK(vkEndCommandBuffer(frame.simulate));
  submit(app, frame.simulate, VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE);

  beginCommands(frame.render);
  vk::writeTimestamp(frame.render, frame.timestamps, 2, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  if (request.render) {
    const hair::Camera& camera = request.camera ? *request.camera : app.scene.camera;
    glm::dmat4 head = hair::simulationTransform(app.scene, double(app.headFrames) * app.scene.solver.frameSeconds);
    hair::recordRender(frame.render, app.context, app.renderer, app.simulation, app.scene, sceneView(app, camera), head,
                       {&frame.timestamps, 4});
  }
  vk::writeTimestamp(frame.render, frame.timestamps, 3, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  if (request.presentImage) recordPresentBlit(frame.render, app, request);
  VK_CHECK(vkEndCommandBuffer(frame.render));
  submit(app, frame.render, request.waitSemaphore, request.signalSemaphore, frame.fence);
  frame.pending = true;
  frame.simulated = request.simulate && app.plan.simulate;
  frame.rendered = request.render;
  ++app.frameCount;
}

void finishFrames(App& app) {
  for (uint32_t i = 0; i < kFramesInFlight; ++i) { // oldest first, so times stay in order
    PerFrame& frame = app.frames[(app.frameCount + i) % kFramesInFlight];
    VK_CHECK(vkWaitForFences(app.context.device, 1, &frame.fence, VK_TRUE, UINT64_MAX));
    collectTimes(app, frame);
  }
}

std::string loopLimitError(const App& app) {
  return loopLimitError(app.context, hair::loopProbeCuts(app.simulation.loopProbe),
                        hair::loopProbeCuts(app.renderer.loopProbe));
}

std::string loopLimitError(const vk::Context& context, uint32_t simulation, uint32_t rendering) {
  if (simulation == 0 && rendering == 0) return "";
  std::string where, remedy;
  if (simulation > 0) {
    where = std::to_string(simulation) + " simulation shader invocation" + (simulation == 1 ? "" : "s");
    remedy = "fewer iterations, substeps, particles per strand or colliders";
  }
  if (rendering > 0) {
    where += (where.empty() ? "" : " and ") + std::to_string(rendering) + " compute rasterizer invocation" +
             (rendering == 1 ? "" : "s");
    remedy += (remedy.empty() ? "" : "; ") + std::string("thinner strands or a farther camera, or expansion geometry");
  }
  return context.deviceName + " ended the loops of " + where + " early (it stops an invocation's loops after " +
         std::to_string(context.loopPassLimit) +
         " passes in all), so the frames are wrong: the split of the work under that limit missed this scene "
         "(please report it, with the scene). Use " +
         remedy + ", or another device";
}

void resetApp(App& app) {
  VK_CHECK(vkDeviceWaitIdle(app.context.device));
  app.headFrames = 0;
  hair::resetSimulation(app.context, app.simulation, app.assets.strands);
}

vk::Rgba8Image renderOffscreen(App& app, uint32_t frames) {
  for (uint32_t i = 0; i < frames; ++i) {
    PerFrame& frame = nextFrame(app);
    FrameRequest request;
    request.render = i + 2 >= frames;
    submitFrame(app, frame, request);
  }
  finishFrames(app);
  return vk::downloadImage(app.context, app.renderer.target.resolved);
}

CpuBaseline cpuBaseline(const App& app) {
  CpuBaseline baseline;
  baseline.threads = std::max(1u, std::thread::hardware_concurrency());
  baseline.oneThread = baseline.allThreads = hair::referenceInitialState<CpuBaseline::Real>(app.assets.strands);
  return baseline;
}

void timeCpuFrame(App& app, CpuBaseline& baseline) {
  finishFrames(app);
  uint64_t gpuFrame = app.headFrames > 0 ? app.headFrames - 1 : 0;
  if (baseline.frame < gpuFrame) {
    for (; baseline.frame < gpuFrame; ++baseline.frame)
      for (const hair::StepInput& step : hair::frameSteps(app.scene, baseline.frame))
        hair::referenceStep(baseline.oneThread, app.assets.strands, step, app.scene.colliders, baseline.threads);
    baseline.allThreads = baseline.oneThread; // the same state: a strand steps alike on any thread
  }
  if (baseline.oneThreadMs.empty()) baseline.firstTimed = baseline.frame;
  std::vector<hair::StepInput> steps = hair::frameSteps(app.scene, baseline.frame++);
  for (uint32_t threads : {1u, baseline.threads}) {
    hair::BasicReferenceState<CpuBaseline::Real>& state = threads == 1 ? baseline.oneThread : baseline.allThreads;
    auto start = std::chrono::steady_clock::now();
    for (const hair::StepInput& step : steps)
      hair::referenceStep(state, app.assets.strands, step, app.scene.colliders, threads);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    (threads == 1 ? baseline.oneThreadMs : baseline.allThreadsMs).push_back(ms);
  }
}

bool wantsCpuFrame(const CpuBaseline& baseline, size_t most, double seconds) {
  size_t timed = baseline.oneThreadMs.size();
  double spentMs = 0.0;
  for (const std::vector<double>* ms : {&baseline.oneThreadMs, &baseline.allThreadsMs})
    for (double frame : *ms)
      spentMs += frame;
  return timed < most && (timed < 3 || spentMs < 1e3 * seconds);
}

hair::View sceneView(const App& app, const hair::Camera& camera) {
  hair::Camera relative = camera; // the GPU works in simulation space: world minus the head's origin
  relative.eye -= hair::simulationOrigin(app.scene);
  relative.target -= hair::simulationOrigin(app.scene);
  return {relative.eye, hair::viewProjection(relative, app.scene.width, app.scene.height)};
}

} // namespace app
