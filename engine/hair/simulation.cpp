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

Simulation createSimulation(const vk::Context& context, const StrandSet& set, bool collide) {
  Simulation simulation;
  simulation.strandCount = set.strandCount();
  simulation.particleCount = set.particleCount();
  VkDeviceSize vec4Bytes = VkDeviceSize(set.particleCount()) * sizeof(glm::vec4);
  VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  simulation.positions = vk::createDeviceBuffer(context, vec4Bytes, storage);
  simulation.velocities = vk::createDeviceBuffer(context, vec4Bytes, storage);
  simulation.tangents = vk::createDeviceBuffer(context, vec4Bytes, storage);
  simulation.strands = vk::createDeviceBuffer(context, set.strands.size() * sizeof(gpu::Strand), storage);
  simulation.restLengths = vk::createDeviceBuffer(context, set.restLengths.size() * sizeof(float), storage);
  vk::uploadBuffer(context, simulation.strands, set.strands.data(), set.strands.size() * sizeof(gpu::Strand));
  vk::uploadBuffer(context, simulation.restLengths, set.restLengths.data(), set.restLengths.size() * sizeof(float));
  resetSimulation(context, simulation, set);

  VkShaderStageFlags compute = VK_SHADER_STAGE_COMPUTE_BIT;
  simulation.setLayout = vk::createPushDescriptorLayout(context, {
      {gpu::kBindingPositions, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingVelocities, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingTangents, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingStrands, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
      {gpu::kBindingRestLengths, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, compute},
  });
  simulation.layout = vk::createPipelineLayout(context, simulation.setLayout, compute, sizeof(gpu::StepParams));
  vk::SpecConstants constants;
  constants.set(gpu::kSpecLocalSize, gpu::kSimulateLocalSize);
  constants.set(gpu::kSpecCollideSphere, collide ? 1 : 0);
  VkShaderModule shader = vk::loadShader(context, "simulate.comp");
  simulation.pipeline = vk::createComputePipeline(context, simulation.layout, shader, constants);
  vkDestroyShaderModule(context.device, shader, nullptr);
  return simulation;
}

void destroySimulation(const vk::Context& context, Simulation& simulation) {
  vkDestroyPipeline(context.device, simulation.pipeline, nullptr);
  vkDestroyPipelineLayout(context.device, simulation.layout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, simulation.setLayout, nullptr);
  for (vk::Buffer* buffer : {&simulation.positions, &simulation.velocities, &simulation.tangents,
                             &simulation.strands, &simulation.restLengths})
    vk::destroyBuffer(context, *buffer);
  simulation = Simulation{};
}

void resetSimulation(const vk::Context& context, const Simulation& simulation, const StrandSet& set) {
  size_t bytes = set.positions.size() * sizeof(glm::vec4);
  std::vector<glm::vec4> zeros(set.positions.size(), glm::vec4(0.0f));
  vk::uploadBuffer(context, simulation.positions, set.positions.data(), bytes);
  vk::uploadBuffer(context, simulation.velocities, zeros.data(), bytes);
  std::vector<glm::vec4> tangents = initialTangents(set);
  vk::uploadBuffer(context, simulation.tangents, tangents.data(), bytes);
}

gpu::StepParams stepParams(const StepInput& step, uint32_t strandCount) {
  gpu::StepParams params = {};
  params.headTransform = glm::mat4(step.headTransform);
  params.gravityDt = glm::vec4(glm::vec3(step.gravity), float(step.dtSeconds));
  params.collider = glm::vec4(glm::vec3(step.colliderCentre), float(step.colliderRadius));
  params.damping = float(step.damping);
  params.strandCount = strandCount;
  params.writeTangents = step.writeTangents ? 1 : 0;
  return params;
}

void recordSimulation(VkCommandBuffer cmd, const vk::Context& context, const Simulation& simulation,
                      const std::vector<StepInput>& steps) {
  if (simulation.strandCount == 0 || steps.empty()) return;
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
  VkWriteDescriptorSet writes[] = {
      vk::storageBufferWrite(gpu::kBindingPositions, &buffers[0]),
      vk::storageBufferWrite(gpu::kBindingVelocities, &buffers[1]),
      vk::storageBufferWrite(gpu::kBindingTangents, &buffers[2]),
      vk::storageBufferWrite(gpu::kBindingStrands, &buffers[3]),
      vk::storageBufferWrite(gpu::kBindingRestLengths, &buffers[4])};
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, simulation.layout, 0, 5, writes);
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
