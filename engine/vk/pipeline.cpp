// Pipelines: every one is created once, at start-up, from SPIR-V compiled at build time.
#include "pipeline.h"

#include "check.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>

#ifndef STRANDS_SHADER_DIR
#define STRANDS_SHADER_DIR "shaders"
#endif

namespace vk {

void SpecConstants::set(uint32_t id, uint32_t value) {
  for (size_t i = 0; i < entries.size(); ++i)
    if (entries[i].constantID == id) {
      values[i] = value;
      return;
    }
  entries.push_back({id, uint32_t(values.size() * sizeof(uint32_t)), sizeof(uint32_t)});
  values.push_back(value);
}

std::string shaderDirectory() {
  const char* override = std::getenv("STRANDS_SHADER_DIR");
  return override ? override : STRANDS_SHADER_DIR;
}

VkShaderModule loadShader(const Context& context, const std::string& stem) {
  std::string path = shaderDirectory() + "/" + stem + ".spv";
  std::ifstream file(path, std::ios::binary);
  std::vector<char> code((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (!file.good() && !file.eof()) code.clear();
  if (code.empty() || code.size() % 4 != 0) {
    std::fprintf(stderr, "%s: missing or not SPIR-V (build the project, or set STRANDS_SHADER_DIR)\n", path.c_str());
    std::exit(1);
  }
  VkShaderModuleCreateInfo info = {VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  info.codeSize = code.size();
  info.pCode = reinterpret_cast<const uint32_t*>(code.data());
  VkShaderModule module;
  VK_CHECK(vkCreateShaderModule(context.device, &info, nullptr, &module));
  return module;
}

VkDescriptorSetLayout createPushDescriptorLayout(const Context& context,
                                                 const std::vector<DescriptorBinding>& bindings) {
  std::vector<VkDescriptorSetLayoutBinding> layoutBindings;
  for (const DescriptorBinding& binding : bindings)
    layoutBindings.push_back({binding.binding, binding.type, 1, binding.stages, nullptr});
  VkDescriptorSetLayoutCreateInfo info = {VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  info.bindingCount = uint32_t(layoutBindings.size());
  info.pBindings = layoutBindings.data();
  VkDescriptorSetLayout layout;
  VK_CHECK(vkCreateDescriptorSetLayout(context.device, &info, nullptr, &layout));
  return layout;
}

VkPipelineLayout createPipelineLayout(const Context& context, VkDescriptorSetLayout setLayout,
                                      VkShaderStageFlags pushStages, uint32_t pushSize) {
  VkPushConstantRange range = {pushStages, 0, pushSize};
  VkPipelineLayoutCreateInfo info = {VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  info.setLayoutCount = 1;
  info.pSetLayouts = &setLayout;
  info.pushConstantRangeCount = pushSize > 0 ? 1 : 0;
  info.pPushConstantRanges = &range;
  VkPipelineLayout layout;
  VK_CHECK(vkCreatePipelineLayout(context.device, &info, nullptr, &layout));
  return layout;
}

static VkSpecializationInfo specializationInfo(const SpecConstants& constants) {
  VkSpecializationInfo info = {};
  info.mapEntryCount = uint32_t(constants.entries.size());
  info.pMapEntries = constants.entries.data();
  info.dataSize = constants.values.size() * sizeof(uint32_t);
  info.pData = constants.values.data();
  return info;
}

VkPipeline createComputePipeline(const Context& context, VkPipelineLayout layout, VkShaderModule shader,
                                 const SpecConstants& constants) {
  VkSpecializationInfo specialization = specializationInfo(constants);
  VkComputePipelineCreateInfo info = {VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = shader;
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = &specialization;
  info.layout = layout;
  VkPipeline pipeline;
  VK_CHECK(vkCreateComputePipelines(context.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
  return pipeline;
}

VkPipeline createGraphicsPipeline(const Context& context, VkPipelineLayout layout, const GraphicsPipelineDesc& desc) {
  VkSpecializationInfo specialization = specializationInfo(desc.constants);
  std::vector<VkPipelineShaderStageCreateInfo> stages;
  auto addStage = [&](VkShaderStageFlagBits stage, VkShaderModule module) {
    if (!module) return;
    VkPipelineShaderStageCreateInfo info = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    info.stage = stage;
    info.module = module;
    info.pName = "main";
    info.pSpecializationInfo = &specialization;
    stages.push_back(info);
  };
  addStage(VK_SHADER_STAGE_VERTEX_BIT, desc.vertex);
  addStage(VK_SHADER_STAGE_GEOMETRY_BIT, desc.geometry);
  addStage(VK_SHADER_STAGE_FRAGMENT_BIT, desc.fragment);

  VkPipelineVertexInputStateCreateInfo vertexInput = {VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  VkPipelineInputAssemblyStateCreateInfo assembly = {VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = desc.topology;
  VkPipelineViewportStateCreateInfo viewport = {VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo raster = {VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;
  raster.frontFace = desc.frontFace;
  raster.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo multisample = {VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = desc.samples;
  VkPipelineDepthStencilStateCreateInfo depth = {VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  depth.depthTestEnable = VK_TRUE;
  depth.depthWriteEnable = VK_TRUE;
  depth.depthCompareOp = VK_COMPARE_OP_LESS;
  VkPipelineColorBlendAttachmentState attachment = {};
  attachment.colorWriteMask =
      VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
  VkPipelineColorBlendStateCreateInfo blend = {VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend.attachmentCount = 1;
  blend.pAttachments = &attachment;
  VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR, VK_DYNAMIC_STATE_CULL_MODE};
  VkPipelineDynamicStateCreateInfo dynamic = {VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dynamic.dynamicStateCount = desc.dynamicCullMode ? 3 : 2;
  dynamic.pDynamicStates = dynamicStates;

  VkPipelineRenderingCreateInfo rendering = {VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
  rendering.colorAttachmentCount = 1;
  rendering.pColorAttachmentFormats = &desc.colorFormat;
  rendering.depthAttachmentFormat = desc.depthFormat;

  VkGraphicsPipelineCreateInfo info = {VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  info.pNext = &rendering;
  info.stageCount = uint32_t(stages.size());
  info.pStages = stages.data();
  info.pVertexInputState = &vertexInput;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = layout;
  VkPipeline pipeline;
  VK_CHECK(vkCreateGraphicsPipelines(context.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
  return pipeline;
}

namespace {
// One descriptor of `type` at `binding`; the caller points it at its buffer, image or view.
VkWriteDescriptorSet descriptorWrite(uint32_t binding, VkDescriptorType type) {
  VkWriteDescriptorSet write = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = type;
  return write;
}
} // namespace

VkWriteDescriptorSet storageBufferWrite(uint32_t binding, const VkDescriptorBufferInfo* info) {
  VkWriteDescriptorSet write = descriptorWrite(binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  write.pBufferInfo = info;
  return write;
}

VkWriteDescriptorSet uniformBufferWrite(uint32_t binding, const VkDescriptorBufferInfo* info) {
  VkWriteDescriptorSet write = descriptorWrite(binding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER);
  write.pBufferInfo = info;
  return write;
}

VkWriteDescriptorSet sampledImageWrite(uint32_t binding, const VkDescriptorImageInfo* info) {
  return imageWrite(binding, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, info);
}

VkWriteDescriptorSet imageWrite(uint32_t binding, VkDescriptorType type, const VkDescriptorImageInfo* info) {
  VkWriteDescriptorSet write = descriptorWrite(binding, type);
  write.pImageInfo = info;
  return write;
}

VkWriteDescriptorSet uniformTexelBufferWrite(uint32_t binding, const VkBufferView* view) {
  VkWriteDescriptorSet write = descriptorWrite(binding, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER);
  write.pTexelBufferView = view;
  return write;
}

} // namespace vk
