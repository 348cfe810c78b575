// Strand renderer set-up and recording.
#include "renderer.h"

#include "textures.h"

#include "../vk/check.h"

#include <glm/gtc/matrix_transform.hpp>

namespace hair {
namespace {

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

gpu::Material materialBlock(const Scene& scene) {
  const MaterialSettings& m = scene.material;
  gpu::Material block = {};
  block.lightDirection = glm::vec4(glm::normalize(glm::vec3(m.lightDirection)), 0.0f);
  block.lightColor = glm::vec4(glm::vec3(m.lightColor), float(m.lightIntensity));
  block.diffuseColor = glm::vec4(glm::vec3(m.diffuseColor), float(m.diffuseScale));
  block.specularColor1 = glm::vec4(glm::vec3(m.specularColor1), float(m.shininess1));
  block.specularColor2 = glm::vec4(glm::vec3(m.specularColor2), float(m.shininess2));
  block.params = glm::vec4(float(m.diffuseBias), float(m.textureRepeat), float(m.ambient), 0.0f);
  block.headColor = glm::vec4(glm::vec3(m.headColor), 1.0f);
  return block;
}

RenderTarget createTarget(const vk::Context& context, uint32_t width, uint32_t height) {
  RenderTarget target;
  target.samples = context.maxColorDepthSamples;
  target.resolved = vk::createImage(context, width, height, kColorFormat,
                                    VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  if (target.samples != VK_SAMPLE_COUNT_1_BIT)
    target.color = vk::createImage(context, width, height, kColorFormat,
                                   VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                                   target.samples);
  target.depth = vk::createImage(context, width, height, kDepthFormat,
                                 VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, target.samples);
  return target;
}

void createPipelines(const vk::Context& context, StrandRenderer& renderer) {
  VkShaderStageFlags vertexGeometry = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT;
  VkShaderStageFlags graphics = vertexGeometry | VK_SHADER_STAGE_FRAGMENT_BIT;
  renderer.setLayout = vk::createPushDescriptorLayout(context, {
      {gpu::kBindingRenderPositions, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_VERTEX_BIT},
      {gpu::kBindingRenderTangents, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_VERTEX_BIT},
      {gpu::kBindingRenderAttributes, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_VERTEX_BIT},
      {gpu::kBindingMaterial, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_SHADER_STAGE_FRAGMENT_BIT},
      {gpu::kBindingStrandTexture, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT},
      {gpu::kBindingBaseTexture, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT},
  });
  renderer.layout = vk::createPipelineLayout(context, renderer.setLayout, graphics, 128);

  vk::GraphicsPipelineDesc strands;
  strands.vertex = vk::loadShader(context, "strands.vert");
  strands.geometry = vk::loadShader(context, "strands.geom");
  strands.fragment = vk::loadShader(context, "strands.frag");
  strands.topology = VK_PRIMITIVE_TOPOLOGY_LINE_LIST;
  strands.colorFormat = kColorFormat;
  strands.depthFormat = kDepthFormat;
  strands.samples = renderer.target.samples;
  renderer.strandPipeline = vk::createGraphicsPipeline(context, renderer.layout, strands);

  vk::GraphicsPipelineDesc head = strands;
  head.vertex = vk::loadShader(context, "head.vert");
  head.geometry = VK_NULL_HANDLE;
  head.fragment = vk::loadShader(context, "head.frag");
  head.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  head.cullMode = VK_CULL_MODE_BACK_BIT;
  renderer.headPipeline = vk::createGraphicsPipeline(context, renderer.layout, head);

  for (VkShaderModule module : {strands.vertex, strands.geometry, strands.fragment, head.vertex, head.fragment})
    vkDestroyShaderModule(context.device, module, nullptr);
}

} // namespace

StrandRenderer createRenderer(const vk::Context& context, const StrandSet& set, const Scene& scene,
                              uint32_t width, uint32_t height) {
  StrandRenderer renderer;
  renderer.strandCount = set.strandCount();
  std::vector<uint32_t> indices = segmentIndices(set);
  renderer.indexCount = uint32_t(indices.size());
  renderer.indices = vk::createDeviceBuffer(context, indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  vk::uploadBuffer(context, renderer.indices, indices.data(), indices.size() * sizeof(uint32_t));
  size_t attributeBytes = set.attributes.size() * sizeof(gpu::ParticleAttributes);
  renderer.attributes = vk::createDeviceBuffer(context, attributeBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::uploadBuffer(context, renderer.attributes, set.attributes.data(), attributeBytes);
  gpu::Material material = materialBlock(scene);
  renderer.material = vk::createDeviceBuffer(context, sizeof(material), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
  vk::uploadBuffer(context, renderer.material, &material, sizeof(material));

  VkImageUsageFlags sampled = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  renderer.strandTexture = vk::createImage(context, kTextureSize, kTextureSize, kColorFormat, sampled);
  renderer.baseTexture = vk::createImage(context, kTextureSize, kTextureSize, kColorFormat, sampled);
  vk::uploadImageRgba8(context, renderer.strandTexture, makeStrandTexture(scene.material).data());
  vk::uploadImageRgba8(context, renderer.baseTexture, makeBaseTexture(scene.material).data());
  renderer.sampler = vk::createLinearRepeatSampler(context);

  renderer.target = createTarget(context, width, height);
  createPipelines(context, renderer);
  return renderer;
}

void destroyRenderer(const vk::Context& context, StrandRenderer& renderer) {
  vkDestroyPipeline(context.device, renderer.strandPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.headPipeline, nullptr);
  vkDestroyPipelineLayout(context.device, renderer.layout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, renderer.setLayout, nullptr);
  vkDestroySampler(context.device, renderer.sampler, nullptr);
  for (vk::Image* image : {&renderer.strandTexture, &renderer.baseTexture, &renderer.target.resolved,
                           &renderer.target.depth})
    vk::destroyImage(context, *image);
  if (renderer.target.color.image) vk::destroyImage(context, renderer.target.color);
  for (vk::Buffer* buffer : {&renderer.indices, &renderer.attributes, &renderer.material})
    vk::destroyBuffer(context, *buffer);
  renderer = StrandRenderer{};
}

glm::mat4 viewProjection(const Camera& camera, uint32_t width, uint32_t height) {
  glm::dmat4 view = glm::lookAt(camera.eye, camera.target, glm::dvec3(0.0, 1.0, 0.0));
  glm::dmat4 projection = glm::perspectiveRH_ZO(glm::radians(camera.fovYDegrees), double(width) / height,
                                                camera.nearMeters, camera.farMeters);
  projection[1][1] *= -1.0; // Vulkan's clip space has y down
  return glm::mat4(projection * view);
}

namespace {

void beginTarget(VkCommandBuffer cmd, const RenderTarget& target) {
  const VkImageLayout attachment = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  // Last frame's copy or blit read the resolved image; this frame overwrites it.
  vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, attachment,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_NONE,
                   VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  if (target.color.image) // last frame's resolve read the multisampled image
    vk::imageBarrier(cmd, target.color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, attachment,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_NONE,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                     VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT);
  // Last frame's depth tests are done before this frame clears depth.
  VkPipelineStageFlags2 depthStages =
      VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
  vk::imageBarrier(cmd, target.depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                   VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                   depthStages,
                   VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);

  VkRenderingAttachmentInfo color = {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  color.imageView = target.color.image ? target.color.view : target.resolved.view;
  color.imageLayout = attachment;
  color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  color.storeOp = target.color.image ? VK_ATTACHMENT_STORE_OP_DONT_CARE : VK_ATTACHMENT_STORE_OP_STORE;
  color.clearValue.color = {{0.16f, 0.17f, 0.19f, 1.0f}};
  if (target.color.image) {
    color.resolveMode = VK_RESOLVE_MODE_AVERAGE_BIT;
    color.resolveImageView = target.resolved.view;
    color.resolveImageLayout = attachment;
  }
  VkRenderingAttachmentInfo depth = {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  depth.imageView = target.depth.view;
  depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth.clearValue.depthStencil = {1.0f, 0};

  VkRenderingInfo info = {VK_STRUCTURE_TYPE_RENDERING_INFO};
  info.renderArea = {{0, 0}, target.resolved.extent};
  info.layerCount = 1;
  info.colorAttachmentCount = 1;
  info.pColorAttachments = &color;
  info.pDepthAttachment = &depth;
  vkCmdBeginRendering(cmd, &info);
  VkExtent2D extent = target.resolved.extent;
  VkViewport viewport = {0.0f, 0.0f, float(extent.width), float(extent.height), 0.0f, 1.0f};
  VkRect2D scissor = {{0, 0}, extent};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
}

} // namespace

void recordRender(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                  const Simulation& simulation, const Scene& scene, const View& view,
                  const glm::dmat4& headToWorld) {
  beginTarget(cmd, renderer.target);
  VkDescriptorBufferInfo buffers[] = {{simulation.positions.buffer, 0, VK_WHOLE_SIZE},
                                      {simulation.tangents.buffer, 0, VK_WHOLE_SIZE},
                                      {renderer.attributes.buffer, 0, VK_WHOLE_SIZE},
                                      {renderer.material.buffer, 0, VK_WHOLE_SIZE}};
  VkDescriptorImageInfo images[] = {
      {renderer.sampler, renderer.strandTexture.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
      {renderer.sampler, renderer.baseTexture.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
  VkWriteDescriptorSet writes[] = {vk::storageBufferWrite(gpu::kBindingRenderPositions, &buffers[0]),
                                   vk::storageBufferWrite(gpu::kBindingRenderTangents, &buffers[1]),
                                   vk::storageBufferWrite(gpu::kBindingRenderAttributes, &buffers[2]),
                                   vk::uniformBufferWrite(gpu::kBindingMaterial, &buffers[3]),
                                   vk::sampledImageWrite(gpu::kBindingStrandTexture, &images[0]),
                                   vk::sampledImageWrite(gpu::kBindingBaseTexture, &images[1])};
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.layout, 0, 6, writes);
  VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;

  gpu::HeadDrawParams head = {};
  head.viewProjection = view.viewProjection;
  head.model = glm::mat4(glm::scale(headToWorld, glm::dvec3(scene.head.radiusMeters)));
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.headPipeline);
  vkCmdPushConstants(cmd, renderer.layout, stages, 0, sizeof(head), &head);
  vkCmdDraw(cmd, gpu::kHeadStacks * gpu::kHeadSlices * 6, 1, 0, 0);

  if (renderer.indexCount > 0) {
    gpu::DrawParams draw = {};
    draw.viewProjection = view.viewProjection;
    draw.eye = glm::vec4(glm::vec3(view.eye), 1.0f);
    draw.widthCount = glm::vec4(float(scene.material.rootWidthMeters), float(scene.material.tipWidthMeters),
                                float(renderer.strandCount), 0.0f);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.strandPipeline);
    vkCmdPushConstants(cmd, renderer.layout, stages, 0, sizeof(draw), &draw);
    vkCmdBindIndexBuffer(cmd, renderer.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, renderer.indexCount, 1, 0, 0, 0);
  }
  vkCmdEndRendering(cmd);
  // The resolved image is copied to the host or blitted to the swapchain next.
  vk::imageBarrier(cmd, renderer.target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT,
                   VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                   VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
}

} // namespace hair
