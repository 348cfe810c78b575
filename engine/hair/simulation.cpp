// GPU simulation set-up and recording.
#include "simulation.h"

#include "../vk/check.h"

namespace hair {
namespace {

std::vector<glm::vec4> initialTangents(const StrandSet& set) {
  std::vector<glm::vec4> tangents(set.particleCount(), glm::vec4(0.0f));
  for (const gpu::Strand& strand : set.strands)
    for (uint32_t i = 0; i < strand.particleCount; ++i) {
      uint32_t a = strand.firstParticle + (i > 0 ? i - 1 : 0);
      uint32_t b = strand.firstParticle + std::min(i + 1, strand.particleCount - 1);
      glm::vec3 d = glm::vec3(set.positions[b] - set.positions[a]);
      tangents[strand.firstParticle + i] = glm::vec4(glm::length(d) > 0 ? glm::normalize(d) : glm::vec3(strand.directionLocal), 0.0f);
    }
  return tangents;
}

} // namespace

namespace {

vk::Buffer planBuffer(const vk::Context& context, const FramePlan& plan, const char* name) {
  if (!plan.hasBuffer(name)) return vk::Buffer{};
  return vk::createDeviceBuffer(context, plan.bufferBytes(name), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
}

void createPipeline(const vk::Context& context, const FramePlan& plan, Simulation& simulation) {
  VkShaderStageFlags compute = VK_SHADER_STAGE_COMPUTE_BIT;
  std::vector<vk::DescriptorBinding> bindings = {
      {gpu::kBindingPositions, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingVelocities, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingTangents, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingStrands, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingRestLengths, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute}};
  if (plan.colliderCount > 0) bindings.push_back({gpu::kBindingColliders, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute});
  simulation.setLayout = vk::createPushDescriptorLayout(context, bindings);
  simulation.layout = vk::createPipelineLayout(context, simulation.setLayout, compute, sizeof(gpu::StepParams));
  vk::SpecConstants constants;
  constants.set(gpu::kSpecLocalSize, gpu::kSimulateLocalSize);
  if (plan.colliderCount > 0) constants.set(gpu::kSpecColliderCount, plan.colliderCount);
  VkShaderModule shader = vk::loadShader(context, plan.pipeline("simulate")->shaders.front());
  simulation.pipeline = vk::createComputePipeline(context, simulation.layout, shader, constants);
  vkDestroyShaderModule(context.device, shader, nullptr);
}

} // namespace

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
  simulation.colliders = planBuffer(context, plan, "colliders");
  if (simulation.strands.buffer) {
    vk::uploadBuffer(context, simulation.strands, set.strands.data(), set.strands.size() * sizeof(gpu::Strand));
    vk::uploadBuffer(context, simulation.restLengths, set.restLengths.data(), set.restLengths.size() * sizeof(float));
  }
  if (simulation.colliders.buffer) {
    std::vector<glm::vec4> spheres;
    for (const SphereCollider& collider : colliders)
      spheres.push_back(glm::vec4(glm::vec3(collider.centre), float(collider.radiusMeters)));
    vk::uploadBuffer(context, simulation.colliders, spheres.data(), spheres.size() * sizeof(glm::vec4));
  }
  resetSimulation(context, simulation, set);
  if (plan.simulate) createPipeline(context, plan, simulation);
  return simulation;
}

void destroySimulation(const vk::Context& context, Simulation& simulation) {
  vkDestroyPipeline(context.device, simulation.pipeline, nullptr);
  vkDestroyPipelineLayout(context.device, simulation.layout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, simulation.setLayout, nullptr);
  for (vk::Buffer* buffer : {&simulation.positions, &simulation.velocities, &simulation.tangents, &simulation.strands,
                             &simulation.restLengths, &simulation.colliders})
    if (buffer->buffer) vk::destroyBuffer(context, *buffer);
  simulation = Simulation{};
}

void resetSimulation(const vk::Context& context, const Simulation& simulation, const StrandSet& set) {
  size_t bytes = set.positions.size() * sizeof(glm::vec4);
  std::vector<glm::vec4> zeros(set.positions.size(), glm::vec4(0.0f));
  vk::uploadBuffer(context, simulation.positions, set.positions.data(), bytes);
  if (simulation.velocities.buffer) vk::uploadBuffer(context, simulation.velocities, zeros.data(), bytes);
  std::vector<glm::vec4> tangents = initialTangents(set);
  vk::uploadBuffer(context, simulation.tangents, tangents.data(), bytes);
}

gpu::StepParams stepParams(const StepInput& step, uint32_t strandCount) {
  gpu::StepParams params = {};
  params.headTransform = glm::mat4(step.headTransform);
  params.gravityDt = glm::vec4(glm::vec3(step.gravity), float(step.dtSeconds));
  params.damping = float(step.damping);
  params.strandCount = strandCount;
  params.writeTangents = step.writeTangents ? 1 : 0;
  return params;
}

void recordSimulation(VkCommandBuffer cmd, const vk::Context& context, const Simulation& simulation,
                      const std::vector<StepInput>& steps) {
  if (!simulation.pipeline || steps.empty()) return;
  // The previous frame's step wrote and its draw read the buffers this step rewrites.
  vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT |
                             VK_PIPELINE_STAGE_2_GEOMETRY_SHADER_BIT,
                    VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                    VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, simulation.pipeline);
  VkDescriptorBufferInfo buffers[] = {
      {simulation.positions.buffer, 0, VK_WHOLE_SIZE}, {simulation.velocities.buffer, 0, VK_WHOLE_SIZE},
      {simulation.tangents.buffer, 0, VK_WHOLE_SIZE},  {simulation.strands.buffer, 0, VK_WHOLE_SIZE},
                                      {simulation.restLengths.buffer, 0, VK_WHOLE_SIZE}};
  VkDescriptorBufferInfo colliders = {simulation.colliders.buffer, 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet writes[] = {
      vk::storageBufferWrite(gpu::kBindingPositions, &buffers[0]),
      vk::storageBufferWrite(gpu::kBindingVelocities, &buffers[1]),
      vk::storageBufferWrite(gpu::kBindingTangents, &buffers[2]),
      vk::storageBufferWrite(gpu::kBindingStrands, &buffers[3]),
                                   vk::storageBufferWrite(gpu::kBindingRestLengths, &buffers[4]),
                                   vk::storageBufferWrite(gpu::kBindingColliders, &colliders)};
  uint32_t writeCount = simulation.colliders.buffer ? 6 : 5;
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, simulation.layout, 0, writeCount, writes);
  for (size_t i = 0; i < steps.size(); ++i) {
    if (i > 0) // each substep reads what the previous one wrote
      vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                        VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                        VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
    gpu::StepParams params = stepParams(steps[i], simulation.strandCount);
    vkCmdPushConstants(cmd, simulation.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    vkCmdDispatch(cmd, vk::groupCount(simulation.strandCount, gpu::kSimulateLocalSize), 1, 1);
  }
  // The renderer's vertex and geometry shaders read positions and tangents.
  vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_2_GEOMETRY_SHADER_BIT,
                    VK_ACCESS_2_SHADER_STORAGE_READ_BIT);
}

} // namespace hair
