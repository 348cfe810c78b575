// Shader modules loaded by stem from the build tree, push-descriptor set layouts, and compute and
// graphics pipelines with specialization constants (how a scene switches features off).
#pragma once
#include "context.h"

#include <string>
#include <vector>

namespace vk {

// Specialization constants: 32-bit values by id.
struct SpecConstants {
  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> values;
  void set(uint32_t id, uint32_t value);
};

// Loads `<shader dir>/<stem>.spv`, e.g. "simulate.comp". Aborts with a message if it is missing.
VkShaderModule loadShader(const Context& context, const std::string& stem);
// The folder the build compiled the shaders into (STRANDS_SHADER_DIR, or $STRANDS_SHADER_DIR).
std::string shaderDirectory();

struct DescriptorBinding {
  uint32_t binding;
  VkDescriptorType type;
  VkShaderStageFlags stages;
};
VkDescriptorSetLayout createPushDescriptorLayout(const Context& context,
                                                 const std::vector<DescriptorBinding>& bindings);
VkPipelineLayout createPipelineLayout(const Context& context, VkDescriptorSetLayout setLayout,
                                      VkShaderStageFlags pushStages, uint32_t pushSize);

VkPipeline createComputePipeline(const Context& context, VkPipelineLayout layout, VkShaderModule shader,
                                 const SpecConstants& constants);

struct GraphicsPipelineDesc {
  VkShaderModule vertex = VK_NULL_HANDLE;
  VkShaderModule geometry = VK_NULL_HANDLE; // optional
  VkShaderModule fragment = VK_NULL_HANDLE;
  SpecConstants constants; // given to every stage
  VkPrimitiveTopology topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  // With dynamicCullMode each draw sets the cull mode (vkCmdSetCullMode); without, none is culled.
  bool dynamicCullMode = false;
  VkFrontFace frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  VkFormat colorFormat = VK_FORMAT_R8G8B8A8_UNORM;
  VkFormat depthFormat = VK_FORMAT_D32_SFLOAT;
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
};
VkPipeline createGraphicsPipeline(const Context& context, VkPipelineLayout layout, const GraphicsPipelineDesc& desc);

// Descriptor writes for vkCmdPushDescriptorSetKHR.
VkWriteDescriptorSet storageBufferWrite(uint32_t binding, const VkDescriptorBufferInfo* info);
VkWriteDescriptorSet uniformBufferWrite(uint32_t binding, const VkDescriptorBufferInfo* info);
VkWriteDescriptorSet sampledImageWrite(uint32_t binding, const VkDescriptorImageInfo* info); // combined
VkWriteDescriptorSet imageWrite(uint32_t binding, VkDescriptorType type, const VkDescriptorImageInfo* info);
VkWriteDescriptorSet uniformTexelBufferWrite(uint32_t binding, const VkBufferView* view);

// Groups needed to cover `threads` invocations with `localSize` threads each.
inline uint32_t groupCount(uint32_t threads, uint32_t localSize) {
  return (threads + localSize - 1) / localSize;
}

} // namespace vk
