// Strand renderer set-up and recording.
#include "renderer.h"

#include "textures.h"

#include "../vk/check.h"

#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

namespace hair {
namespace {

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

gpu::Material materialBlock(const Scene& scene) {
  const MaterialSettings& m = scene.material;
  gpu::Material block = {};
  const Light& light = scene.light;
  block.lightDirection = glm::vec4(glm::vec3(glm::normalize(light.direction)), 0.0f); // in double: a float may be 0
  block.lightColor = glm::vec4(glm::vec3(light.color), float(light.intensity));
  block.diffuseColor = glm::vec4(glm::vec3(m.diffuseColor), float(m.diffuseScale));
  block.specularColor1 = glm::vec4(glm::vec3(m.specularColor1), float(m.shininess1));
  block.specularColor2 = glm::vec4(glm::vec3(m.specularColor2), float(m.shininess2));
  block.params = glm::vec4(float(m.diffuseBias), float(m.textureRepeat), float(light.ambient), 0.0f);
  block.headColor = glm::vec4(glm::vec3(scene.head.color), 1.0f);
  return block;
}

// With the compute rasterizer the head pass's colour and depth samples are kept and read, and the
// resolved image is written as storage; otherwise the samples never leave the render pass.
// `attachments` false: no head pass (headPassFree), so only the resolved image.
RenderTarget createTarget(const vk::Context& context, uint32_t width, uint32_t height, uint32_t samples,
                          bool computeResolve, bool attachments) {
  RenderTarget target;
  target.samples = VkSampleCountFlagBits(samples);
  target.computeResolve = computeResolve;
  VkImageUsageFlags read = computeResolve ? VK_IMAGE_USAGE_SAMPLED_BIT : 0;
  target.resolved = vk::createImage(
      context, width, height, kColorFormat,
      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT |
          (computeResolve ? VkImageUsageFlags(VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT) : 0));
  if (!attachments) return target;
  if (target.samples != VK_SAMPLE_COUNT_1_BIT)
    target.color =
        vk::createImage(context, width, height, kColorFormat,
                        VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                            (computeResolve ? read : VkImageUsageFlags(VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT)),
                        target.samples);
  target.depth = vk::createImage(context, width, height, kDepthFormat,
                                 VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | read, target.samples);
  return target;
}

VkPipeline createStrandPipeline(const vk::Context& context, const StrandRenderer& renderer, const FramePlan& plan) {
  const std::vector<std::string>& shaders = plan.pipeline("strands")->shaders;
  bool vertexExpansion = plan.expansion == Expansion::Vertex;
  vk::GraphicsPipelineDesc desc;
  desc.vertex = vk::loadShader(context, shaders.front());
  desc.geometry = vertexExpansion ? VK_NULL_HANDLE : vk::loadShader(context, shaders[1]);
  desc.fragment = vk::loadShader(context, shaders.back());
  desc.constants = specConstants(*plan.pipeline("strands"));
  desc.topology = vertexExpansion ? VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST : VK_PRIMITIVE_TOPOLOGY_LINE_LIST;
  desc.colorFormat = kColorFormat;
  desc.depthFormat = kDepthFormat;
  desc.samples = renderer.target.samples;
  VkPipeline pipeline = vk::createGraphicsPipeline(context, renderer.layout, desc);
  for (VkShaderModule module : {desc.vertex, desc.geometry, desc.fragment})
    if (module) vkDestroyShaderModule(context.device, module, nullptr);
  return pipeline;
}

VkPipeline createHeadPipeline(const vk::Context& context, const StrandRenderer& renderer, HeadShape shape) {
  vk::GraphicsPipelineDesc desc;
  desc.vertex = vk::loadShader(context, shape == HeadShape::Mesh ? "mesh.vert" : "head.vert");
  desc.fragment = vk::loadShader(context, "head.frag");
  if (shape == HeadShape::Sphere) {
    // Its facets, as head.vert winds them, are clockwise on the screen where they face the eye;
    // drawHead culls the others where none of them can show (headWhollyBeyondNearPlane).
    desc.frontFace = VK_FRONT_FACE_CLOCKWISE;
    desc.dynamicCullMode = true;
  }
  desc.colorFormat = kColorFormat;
  desc.depthFormat = kDepthFormat;
  desc.samples = renderer.target.samples;
  VkPipeline pipeline = vk::createGraphicsPipeline(context, renderer.layout, desc);
  vkDestroyShaderModule(context.device, desc.vertex, nullptr);
  vkDestroyShaderModule(context.device, desc.fragment, nullptr);
  return pipeline;
}

// The compute rasterizer's four pipelines share one layout: the raster pass reads the strands and
// the keys and writes the keys, the tile marks and the walks it defers, the chunk pass does those
// walks, the list pass lists the marked tiles, and the
// resolve pass reads the strands, the keys, the list, the material, the textures and the head
// pass's samples, and writes the resolved image.
void createComputePipelines(const vk::Context& context, const FramePlan& plan, StrandRenderer& renderer) {
  const VkShaderStageFlags compute = VK_SHADER_STAGE_COMPUTE_BIT;
  const VkDescriptorType storage = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  const VkDescriptorType texels = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
  std::vector<vk::DescriptorBinding> bindings = {
      {gpu::kBindingRenderPositions, texels, compute},
      {gpu::kBindingRenderTangents, texels, compute},
      {gpu::kBindingRenderAttributes, texels, compute},
      {gpu::kBindingRenderSegments, texels, compute},
      {gpu::kBindingVisibility, storage, compute},
      {gpu::kBindingVisibilityIn, texels, compute},
      {gpu::kBindingTiles, storage, compute},
      {gpu::kBindingRasterChunks, storage, compute},
      {gpu::kBindingRasterLoopProbe, storage, compute},
      {gpu::kBindingMaterial, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, compute},
      {gpu::kBindingStrandTexture, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, compute},
      {gpu::kBindingBaseTexture, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, compute},
      {gpu::kBindingHeadDepth, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, compute},
      {gpu::kBindingResolved, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, compute}};
  if (plan.samples > 1) bindings.push_back({gpu::kBindingHeadColor, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, compute});
  renderer.computeSetLayout = vk::createPushDescriptorLayout(context, bindings);
  renderer.computeLayout = vk::createPipelineLayout(context, renderer.computeSetLayout, compute, gpu::kDrawPushBytes);
  auto create = [&](const char* name) { // the planned shader with the planned constants, and the probe's
    const PipelinePlan& planned = *plan.pipeline(name);
    VkShaderModule shader = vk::loadShader(context, planned.shaders.front());
    vk::SpecConstants constants = specConstants(planned);
    constants.set(gpu::kSpecLoopProbe, renderer.loopProbe.buffer ? 1u : 0u);
    // The fixed-function rasterizer's sub-pixel grid, which the raster pass snaps the corners to.
    constants.set(gpu::kSpecSubpixelBits, context.properties.limits.subPixelPrecisionBits);
    VkPipeline pipeline = vk::createComputePipeline(context, renderer.computeLayout, shader, constants);
    vkDestroyShaderModule(context.device, shader, nullptr);
    return pipeline;
  };
  renderer.rasterPipeline = create("strands_raster");
  if (plan.pipeline("strands_raster_chunks")) renderer.chunkPipeline = create("strands_raster_chunks");
  renderer.listPipeline = create("strands_list");
  if (plan.pipeline("strands_resolve")) renderer.resolvePipeline = create("strands_resolve");
  if (plan.pipeline("strands_resolve_headless")) renderer.headlessResolvePipeline = create("strands_resolve_headless");
}

void createPipelines(const vk::Context& context, const FramePlan& plan, StrandRenderer& renderer) {
  bool fixedFunction = plan.drawStrands && plan.expansion != Expansion::Compute;
  VkShaderStageFlags graphics =
      VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  VkShaderStageFlags vertex = VK_SHADER_STAGE_VERTEX_BIT, fragment = VK_SHADER_STAGE_FRAGMENT_BIT;
  const VkDescriptorType storage = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  const VkDescriptorType sampled = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  std::vector<vk::DescriptorBinding> bindings = {{gpu::kBindingMaterial, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, fragment}};
  if (fixedFunction) {
    bindings.push_back({gpu::kBindingRenderPositions, storage, vertex});
    bindings.push_back({gpu::kBindingRenderTangents, storage, vertex});
    bindings.push_back({gpu::kBindingRenderAttributes, storage, vertex});
    bindings.push_back({gpu::kBindingStrandTexture, sampled, fragment});
    bindings.push_back({gpu::kBindingBaseTexture, sampled, fragment});
    if (plan.expansion == Expansion::Vertex) bindings.push_back({gpu::kBindingRenderSegments, storage, vertex});
  }
  if (plan.head == HeadShape::Mesh) {
    bindings.push_back({gpu::kBindingMeshPositions, storage, vertex});
    bindings.push_back({gpu::kBindingMeshNormals, storage, vertex});
  }
  renderer.setLayout = vk::createPushDescriptorLayout(context, bindings);
  renderer.layout = vk::createPipelineLayout(context, renderer.setLayout, graphics, 128);
  if (fixedFunction) renderer.strandPipeline = createStrandPipeline(context, renderer, plan);
  if (plan.drawStrands && !fixedFunction) createComputePipelines(context, plan, renderer);
  if (plan.head != HeadShape::None) renderer.headPipeline = createHeadPipeline(context, renderer, plan.head);
}

vk::Buffer uploadPlanned(const vk::Context& context, const FramePlan& plan, const char* name, VkBufferUsageFlags usage,
                         const void* data) {
  if (!plan.hasBuffer(name)) return vk::Buffer{};
  vk::Buffer buffer = vk::createDeviceBuffer(context, plan.bufferBytes(name), usage);
  vk::uploadBuffer(context, buffer, data, plan.bufferBytes(name));
  return buffer;
}

std::vector<glm::vec4> asVec4(const std::vector<glm::vec3>& values) {
  std::vector<glm::vec4> result;
  for (const glm::vec3& value : values)
    result.push_back(glm::vec4(value, 0.0f));
  return result;
}

} // namespace

StrandRenderer createRenderer(const vk::Context& context, const FramePlan& plan, const StrandSet& set,
                              const Mesh& headMesh, const Scene& scene, const Simulation& simulation) {
  StrandRenderer renderer;
  renderer.strandCount = set.strandCount();
  renderer.head = plan.head;
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
  std::vector<uint32_t> indices = segmentIndices(set);
  renderer.indexCount = uint32_t(indices.size());
  renderer.expansion = plan.expansion;
  renderer.indices =
      uploadPlanned(context, plan, "segment_indices", VK_BUFFER_USAGE_INDEX_BUFFER_BIT | storage, indices.data());
  renderer.attributes = uploadPlanned(context, plan, "attributes", storage, set.attributes.data());
  gpu::Material material = materialBlock(scene);
  renderer.material = uploadPlanned(context, plan, "material", VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, &material);
  renderer.meshIndexCount = plan.headIndexCount;
  if (plan.head == HeadShape::Mesh && !headMesh.positions.empty()) {
    MeshBounds bounds = meshBounds(headMesh);
    renderer.meshLow = bounds.low;
    renderer.meshHigh = bounds.high;
  }
  renderer.meshPositions = uploadPlanned(context, plan, "mesh_positions", storage, asVec4(headMesh.positions).data());
  renderer.meshNormals = uploadPlanned(context, plan, "mesh_normals", storage, asVec4(headMesh.normals).data());
  renderer.meshIndices =
      uploadPlanned(context, plan, "mesh_indices", VK_BUFFER_USAGE_INDEX_BUFFER_BIT, headMesh.indices.data());

  if (plan.drawStrands) {
    VkImageUsageFlags sampled = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    renderer.strandTexture = vk::createImage(context, kTextureSize, kTextureSize, kColorFormat, sampled);
    renderer.baseTexture = vk::createImage(context, kTextureSize, kTextureSize, kColorFormat, sampled);
    vk::uploadImageRgba8(context, renderer.strandTexture, makeStrandTexture(scene.material).data());
    vk::uploadImageRgba8(context, renderer.baseTexture, makeBaseTexture(scene.material).data());
    renderer.sampler = vk::createLinearRepeatSampler(context);
  }
  bool compute = plan.drawStrands && plan.expansion == Expansion::Compute;
  renderer.target = createTarget(context, scene.width, scene.height, plan.samples, compute, !headPassFree(plan));
  if (compute) {
    renderer.visibility =
        vk::createDeviceBuffer(context, plan.bufferBytes("visibility"), storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    renderer.tiles = vk::createDeviceBuffer(
        context, plan.bufferBytes("tiles"),
        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    // A plan made for another device would cut walks short here, or defer them to no pass.
    if (plan.loopPassLimit != context.loopPassLimit) {
      std::fprintf(stderr, "strands: the frame plan was made for a loop-pass limit of %u, the device has %u\n",
                   plan.loopPassLimit, context.loopPassLimit);
      std::abort();
    }
    if (plan.hasBuffer("raster_chunks")) {
      renderer.chunks = vk::createDeviceBuffer(
          context, plan.bufferBytes("raster_chunks"),
          VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
      renderer.walkBudget = context.loopPassLimit / 4 * 3; // the rest of the invocation's passes: set-up, marks
    }
    renderer.loopProbe = createLoopProbe(context);
    renderer.texelViews[0] = vk::createTexelView(context, simulation.positions, VK_FORMAT_R32G32B32A32_SFLOAT);
    renderer.texelViews[1] = vk::createTexelView(context, simulation.tangents, VK_FORMAT_R32_UINT);
    renderer.texelViews[2] = vk::createTexelView(context, renderer.attributes, VK_FORMAT_R32G32_UINT);
    renderer.texelViews[3] = vk::createTexelView(context, renderer.indices, VK_FORMAT_R32G32_UINT);
    renderer.texelViews[4] = vk::createTexelView(context, renderer.visibility, VK_FORMAT_R32G32_UINT);
    renderer.texelViews[5] = vk::createTexelView(context, renderer.visibility, VK_FORMAT_R32_UINT);
  }
  createPipelines(context, plan, renderer);
  return renderer;
}

void destroyRenderer(const vk::Context& context, StrandRenderer& renderer) {
  vkDestroyPipeline(context.device, renderer.strandPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.headPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.rasterPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.chunkPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.listPipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.resolvePipeline, nullptr);
  vkDestroyPipeline(context.device, renderer.headlessResolvePipeline, nullptr);
  vkDestroyPipelineLayout(context.device, renderer.layout, nullptr);
  vkDestroyPipelineLayout(context.device, renderer.computeLayout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, renderer.setLayout, nullptr);
  vkDestroyDescriptorSetLayout(context.device, renderer.computeSetLayout, nullptr);
  vkDestroySampler(context.device, renderer.sampler, nullptr);
  for (VkBufferView view : renderer.texelViews)
    vkDestroyBufferView(context.device, view, nullptr);
  for (vk::Image* image : {&renderer.strandTexture, &renderer.baseTexture, &renderer.target.resolved,
                           &renderer.target.depth, &renderer.target.color})
    if (image->image) vk::destroyImage(context, *image);
  for (vk::Buffer* buffer :
       {&renderer.indices, &renderer.attributes, &renderer.material, &renderer.meshPositions, &renderer.meshNormals,
        &renderer.meshIndices, &renderer.visibility, &renderer.tiles, &renderer.chunks, &renderer.loopProbe})
    if (buffer->buffer) vk::destroyBuffer(context, *buffer);
  renderer = StrandRenderer{};
}

glm::mat4 viewProjection(const Camera& camera, uint32_t width, uint32_t height) {
  // The screen's up is +y, but for a camera that looks straight down or up +y is the view axis,
  // which leaves lookAt no side to the screen (a division by zero): the up is then the direction
  // a camera looking along -z has after tilting to it, -z looking down and +z looking up.
  glm::dvec3 forward = glm::normalize(camera.target - camera.eye), up(0.0, 1.0, 0.0);
  if (glm::length(glm::cross(forward, up)) < 1e-9) up = glm::dvec3(0.0, 0.0, forward.y < 0.0 ? -1.0 : 1.0);
  glm::dmat4 view = glm::lookAt(camera.eye, camera.target, up);
  glm::dmat4 projection = glm::perspectiveRH_ZO(glm::radians(camera.fovYDegrees), double(width) / height,
                                                camera.nearMeters, camera.farMeters);
  projection[1][1] *= -1.0; // Vulkan's clip space has y down
  return glm::mat4(projection * view);
}

namespace {

const VkClearColorValue kBackground = {{0.16f, 0.17f, 0.19f, 1.0f}};

bool wholeTarget(const RenderTarget& target, const VkRect2D& area) {
  return area.offset.x == 0 && area.offset.y == 0 && area.extent.width == target.resolved.extent.width &&
         area.extent.height == target.resolved.extent.height;
}

// Whether the frame has a head pass: a target made without attachments has none (headPassFree).
bool hasHeadPass(const RenderTarget& target) {
  return target.depth.image != VK_NULL_HANDLE;
}

// Clears the resolved image to the background (last frame's copy or blit read it) and leaves it in
// `layout` for the stage and access that write it next.
void clearResolved(VkCommandBuffer cmd, const RenderTarget& target, VkImageLayout layout, VkPipelineStageFlags2 stage,
                   VkAccessFlags2 access) {
  const VkImageLayout cleared = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, cleared,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_CLEAR_BIT,
                   VK_ACCESS_2_TRANSFER_WRITE_BIT);
  VkImageSubresourceRange range = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdClearColorImage(cmd, target.resolved.image, cleared, &kBackground, 1, &range);
  vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, cleared, layout,
                   VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, stage, access);
}

// Begins the head's pass over `area`; where that is less than the whole target, the resolved
// image is first cleared to the background, which the pass's resolve then overwrites in `area`.
void beginTarget(VkCommandBuffer cmd, const RenderTarget& target, const VkRect2D& area) {
  const VkImageLayout attachment = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  // Last frame's copy or blit read the resolved image; this frame overwrites it.
  if (wholeTarget(target, area)) {
    vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, attachment,
                     VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_NONE,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  } else {
    clearResolved(cmd, target, attachment, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  }
  // Last frame's resolve (the render pass's, or the compute resolve) read the samples.
  VkPipelineStageFlags2 resolveStage = target.computeResolve ? VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT : 0;
  if (target.color.image)
    vk::imageBarrier(cmd, target.color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, attachment,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT | resolveStage, VK_ACCESS_2_NONE,
                     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                     VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT);
  // Last frame's depth tests are done before this frame clears depth.
  VkPipelineStageFlags2 depthStages =
      VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
  vk::imageBarrier(cmd, target.depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                   VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, depthStages | resolveStage,
                   VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, depthStages,
                   VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);

  VkRenderingAttachmentInfo color = {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  color.imageView = target.color.image ? target.color.view : target.resolved.view;
  color.imageLayout = attachment;
  color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  color.storeOp =
      target.color.image && !target.computeResolve ? VK_ATTACHMENT_STORE_OP_DONT_CARE : VK_ATTACHMENT_STORE_OP_STORE;
  color.clearValue.color = kBackground;
  if (target.color.image) {
    color.resolveMode = VK_RESOLVE_MODE_AVERAGE_BIT;
    color.resolveImageView = target.resolved.view;
    color.resolveImageLayout = attachment;
  }
  VkRenderingAttachmentInfo depth = {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  depth.imageView = target.depth.view;
  depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth.storeOp = target.computeResolve ? VK_ATTACHMENT_STORE_OP_STORE : VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth.clearValue.depthStencil = {1.0f, 0};

  VkRenderingInfo info = {VK_STRUCTURE_TYPE_RENDERING_INFO};
  info.renderArea = area;
  info.layerCount = 1;
  info.colorAttachmentCount = 1;
  info.pColorAttachments = &color;
  info.pDepthAttachment = &depth;
  vkCmdBeginRendering(cmd, &info);
  VkExtent2D extent = target.resolved.extent;
  VkViewport viewport = {0.0f, 0.0f, float(extent.width), float(extent.height), 0.0f, 1.0f};
  VkRect2D scissor = area;
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
}

// The screen bounds (normalized device x and y) of the unit sphere that `toClip` takes to clip
// space, from the planes x = t w and y = t w tangent to it (the dual of the sphere's quadric,
// diag(1, 1, 1, -1), through the matrix's rows); false where the sphere reaches w <= 0.
bool sphereBounds(const glm::dmat4& toClip, glm::dvec2& low, glm::dvec2& high) {
  auto row = [&](int i) { return glm::dvec4(toClip[0][i], toClip[1][i], toClip[2][i], toClip[3][i]); };
  auto dual = [](glm::dvec4 u, glm::dvec4 v) { return u.x * v.x + u.y * v.y + u.z * v.z - u.w * v.w; };
  glm::dvec4 w = row(3);
  double a = dual(w, w); // negative where the sphere lies wholly at w > 0
  if (!(a < -1e-12 && w.w > 0.0)) return false;
  for (int axis = 0; axis < 2; ++axis) {
    glm::dvec4 r = row(axis);
    double b = dual(r, w), c = dual(r, r), root = std::sqrt(std::max(0.0, b * b - a * c));
    low[axis] = (b + root) / a; // a < 0: the lesser root
    high[axis] = (b - root) / a;
  }
  return std::isfinite(low.x) && std::isfinite(low.y) && std::isfinite(high.x) && std::isfinite(high.y);
}

} // namespace

VkRect2D headArea(const StrandRenderer& renderer, const Scene& scene, const View& view, const glm::dmat4& headToWorld) {
  const RenderTarget& target = renderer.target;
  VkRect2D whole = {{0, 0}, target.resolved.extent}, corner = {{0, 0}, {1, 1}};
  if (!hasHeadPass(target)) return {{0, 0}, {0, 0}};
  if (!target.computeResolve || !target.color.image || renderer.wholeHeadArea) return whole;
  if (renderer.head == HeadShape::None) return corner;
  glm::dmat4 toClip = glm::dmat4(view.viewProjection) * headToWorld;
  glm::dvec2 size(target.resolved.extent.width, target.resolved.extent.height);
  glm::dvec2 low(size), high(0.0);
  if (renderer.head == HeadShape::Sphere) { // its own outline, which its tessellation lies within
    glm::dvec2 ndcLow, ndcHigh;
    if (!sphereBounds(glm::scale(toClip, glm::dvec3(scene.head.radiusMeters)), ndcLow, ndcHigh)) return whole;
    low = (ndcLow * 0.5 + 0.5) * size;
    high = (ndcHigh * 0.5 + 0.5) * size;
  } else { // a mesh: its box's corners projected
    for (int i = 0; i < 8; ++i) {
      glm::dvec3 box((i & 1) ? renderer.meshHigh.x : renderer.meshLow.x,
                     (i & 2) ? renderer.meshHigh.y : renderer.meshLow.y,
                     (i & 4) ? renderer.meshHigh.z : renderer.meshLow.z);
      glm::dvec4 clip = toClip * glm::dvec4(box, 1.0);
      if (!(clip.w > 1e-9)) return whole;
      glm::dvec2 pixel = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * size;
      low = glm::min(low, pixel);
      high = glm::max(high, pixel);
    }
  }
  glm::dvec2 from = glm::clamp(glm::floor(low) - 1.0, glm::dvec2(0.0), size);
  glm::dvec2 to = glm::clamp(glm::ceil(high) + 1.0, glm::dvec2(0.0), size);
  if (!(to.x > from.x && to.y > from.y)) return corner;
  return {{int32_t(from.x), int32_t(from.y)}, {uint32_t(to.x - from.x), uint32_t(to.y - from.y)}};
}

namespace {

// The sphere head's radius in the world: the head's transforms are similarities (a uniform scale, a
// rotation, a translation), so any axis gives the scale.
double worldHeadRadius(const Scene& scene, const glm::dmat4& headToWorld) {
  return scene.head.radiusMeters * glm::length(glm::dvec3(headToWorld[0]));
}

} // namespace

// For the sphere head, the largest ball about its centre inside its tessellation, whose vertices lie
// on the sphere (headOccluder in renderer.h). A facet's
// circumcircle spans less than the grid's larger angular step on the sphere, so its plane lies at
// least R cos(step) from the centre (R: worldHeadRadius). The head must lie wholly beyond the near
// plane, so that the eye is outside it and no facet in front of the ball is clipped away: a ray from
// the eye into the ball then enters the head through a facet facing the eye. No ball (radius 0)
// otherwise, for a mesh head, which may be open, or for none.
glm::vec4 headOccluder(const StrandRenderer& renderer, const Scene& scene, const View& view,
                       const glm::dmat4& headToWorld) {
  if (!headWhollyBeyondNearPlane(renderer, scene, view, headToWorld)) return glm::vec4(0.0f);
  double sphere = worldHeadRadius(scene, headToWorld);
  double step = std::max(glm::pi<double>() / gpu::kHeadStacks, 2.0 * glm::pi<double>() / gpu::kHeadSlices);
  return glm::vec4(glm::vec3(headToWorld[3]), float(renderer.headOcclusion * sphere * std::cos(step)));
}

bool headWhollyBeyondNearPlane(const StrandRenderer& renderer, const Scene& scene, const View& view,
                               const glm::dmat4& headToWorld) {
  if (renderer.head != HeadShape::Sphere || !renderer.headPipeline) return false;
  double sphere = worldHeadRadius(scene, headToWorld);
  glm::dmat4 clip(view.viewProjection);
  glm::dvec4 near(clip[0][2], clip[1][2], clip[2][2], clip[3][2]); // clip z >= 0 (Vulkan's depth range)
  return glm::dot(near, glm::dvec4(glm::dvec3(headToWorld[3]), 1.0)) > sphere * glm::length(glm::dvec3(near));
}

namespace {

void drawHead(VkCommandBuffer cmd, const StrandRenderer& renderer, const Scene& scene, const View& view,
              const glm::dmat4& headToWorld, VkShaderStageFlags stages) {
  gpu::HeadDrawParams head = {};
  head.viewProjection = view.viewProjection;
  glm::dmat4 model = renderer.head == HeadShape::Sphere ? glm::scale(headToWorld, glm::dvec3(scene.head.radiusMeters))
                                                        : headToWorld; // mesh vertices are in head space
  head.model = glm::mat4(model);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.headPipeline);
  vkCmdPushConstants(cmd, renderer.layout, stages, 0, sizeof(head), &head);
  if (renderer.head == HeadShape::Sphere) {
    // Its tessellation is closed and convex (its vertices lie on the sphere), so seen from outside
    // every facet that faces away lies behind one that faces the eye, unless the near plane clips
    // that one away: those are not drawn. They were half the head's draw (README).
    bool hidden = renderer.cullHeadBackFaces && headWhollyBeyondNearPlane(renderer, scene, view, headToWorld);
    vkCmdSetCullMode(cmd, hidden ? VK_CULL_MODE_BACK_BIT : VK_CULL_MODE_NONE);
    vkCmdDraw(cmd, gpu::kHeadStacks * gpu::kHeadSlices * 6, 1, 0, 0);
  } else {
    vkCmdBindIndexBuffer(cmd, renderer.meshIndices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, renderer.meshIndexCount, 1, 0, 0, 0);
  }
}

// What the strands' passes push (shared.h DrawParams): the parameters they share, and each pass's own
// 16 bytes after them.
struct DrawConstants {
  gpu::DrawParams draw;
  glm::vec4 headOccluder; // the passes that make the quads: the ball that hides what lies behind it
  glm::uvec4 headArea;    // the compute rasterizer's list and resolve: the pixels the head pass rendered
};

// Pushes the shared parameters and the pass's own 16 bytes (a vec4 or a uvec4).
template <typename Own>
void pushDraw(VkCommandBuffer cmd, VkPipelineLayout layout, VkShaderStageFlags stages, const gpu::DrawParams& draw,
              const Own& own) {
  static_assert(sizeof(Own) == gpu::kDrawPushBytes - gpu::kDrawPassOffset, "a pass's own 16 bytes");
  vkCmdPushConstants(cmd, layout, stages, 0, sizeof(draw), &draw);
  vkCmdPushConstants(cmd, layout, stages, gpu::kDrawPassOffset, sizeof(own), &own);
}

gpu::DrawParams drawParams(const StrandRenderer& renderer, const Scene& scene, const View& view) {
  gpu::DrawParams draw = {};
  draw.viewProjection = view.viewProjection;
  draw.eye = glm::vec4(glm::vec3(view.eye), 1.0f);
  draw.widthCount = glm::vec4(float(scene.material.rootWidthMeters), float(scene.material.tipWidthMeters),
                              float(renderer.strandCount), 0.0f);
  draw.width = renderer.target.resolved.extent.width;
  draw.height = renderer.target.resolved.extent.height;
  draw.segmentCount = renderer.indexCount / 2;
  draw.walkBudget = renderer.walkBudget;
  return draw;
}

void drawStrands(VkCommandBuffer cmd, const StrandRenderer& renderer, const DrawConstants& constants,
                 VkShaderStageFlags stages) {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.strandPipeline);
  pushDraw(cmd, renderer.layout, stages, constants.draw, constants.headOccluder);
  if (renderer.expansion == Expansion::Vertex) { // six vertices per segment, pulled in the vertex shader
    vkCmdDraw(cmd, renderer.indexCount / 2 * 6, 1, 0, 0);
  } else {
    vkCmdBindIndexBuffer(cmd, renderer.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, renderer.indexCount, 1, 0, 0, 0);
  }
}

void pushDescriptors(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                     const Simulation& simulation) {
  VkDescriptorBufferInfo buffers[] = {
      {simulation.positions.buffer, 0, VK_WHOLE_SIZE},   {simulation.tangents.buffer, 0, VK_WHOLE_SIZE},
      {renderer.attributes.buffer, 0, VK_WHOLE_SIZE},    {renderer.material.buffer, 0, VK_WHOLE_SIZE},
      {renderer.meshPositions.buffer, 0, VK_WHOLE_SIZE}, {renderer.meshNormals.buffer, 0, VK_WHOLE_SIZE},
      {renderer.indices.buffer, 0, VK_WHOLE_SIZE}};
  VkDescriptorImageInfo images[] = {
      {renderer.sampler, renderer.strandTexture.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
      {renderer.sampler, renderer.baseTexture.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
  std::vector<VkWriteDescriptorSet> writes = {vk::uniformBufferWrite(gpu::kBindingMaterial, &buffers[3])};
  if (renderer.strandPipeline) {
    writes.push_back(vk::storageBufferWrite(gpu::kBindingRenderPositions, &buffers[0]));
    writes.push_back(vk::storageBufferWrite(gpu::kBindingRenderTangents, &buffers[1]));
    writes.push_back(vk::storageBufferWrite(gpu::kBindingRenderAttributes, &buffers[2]));
    writes.push_back(vk::sampledImageWrite(gpu::kBindingStrandTexture, &images[0]));
    writes.push_back(vk::sampledImageWrite(gpu::kBindingBaseTexture, &images[1]));
    if (renderer.expansion == Expansion::Vertex)
      writes.push_back(vk::storageBufferWrite(gpu::kBindingRenderSegments, &buffers[6]));
  }
  if (renderer.head == HeadShape::Mesh) {
    writes.push_back(vk::storageBufferWrite(gpu::kBindingMeshPositions, &buffers[4]));
    writes.push_back(vk::storageBufferWrite(gpu::kBindingMeshNormals, &buffers[5]));
  }
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, renderer.layout, 0, uint32_t(writes.size()),
                               writes.data());
}

// A buffer the device may not need (the loop probe, the list of deferred walks), or where it has
// none a stand-in, the tiles, which the shaders never touch at that binding then (built without
// the probe; a walk budget of 0 defers no walk).
VkDescriptorBufferInfo orStandIn(const StrandRenderer& renderer, const vk::Buffer& buffer) {
  return {buffer.buffer ? buffer.buffer : renderer.tiles.buffer, 0, VK_WHOLE_SIZE};
}

// The strands' texel views, at the bindings both compute rasterizer passes read them from.
std::vector<VkWriteDescriptorSet> strandTexelWrites(const StrandRenderer& renderer) {
  return {vk::uniformTexelBufferWrite(gpu::kBindingRenderPositions, &renderer.texelViews[0]),
          vk::uniformTexelBufferWrite(gpu::kBindingRenderTangents, &renderer.texelViews[1]),
          vk::uniformTexelBufferWrite(gpu::kBindingRenderAttributes, &renderer.texelViews[2]),
          vk::uniformTexelBufferWrite(gpu::kBindingRenderSegments, &renderer.texelViews[3])};
}

// The compute rasterizer's first passes, before the head's render pass: every sample back to "no
// strand" and every tile unmarked, then each segment's nearest samples kept and its tiles marked,
// then the marked tiles listed.
void rasterizeStrands(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                      const DrawConstants& constants) {
  const gpu::DrawParams& draw = constants.draw;
  const VkPipelineStageFlags2 compute = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
  const VkAccessFlags2 readWrite = VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
  // Last frame's resolve (and its indirect dispatch) read the keys and the tiles.
  vk::memoryBarrier(cmd, compute | VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT, VK_ACCESS_2_NONE,
                    VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
  vkCmdFillBuffer(cmd, renderer.visibility.buffer, 0, VK_WHOLE_SIZE, 0xFFFFFFFFu);
  uint64_t marks = gpu::kTilesHeaderUints + tileCount(draw.width, draw.height); // the header and a mark per tile
  vkCmdFillBuffer(cmd, renderer.tiles.buffer, 0, marks * sizeof(uint32_t), 0u);
  const uint32_t noChunks[gpu::kRasterChunksHeaderUints] = {0u, 1u, 1u, 0u}; // an empty indirect dispatch
  if (renderer.chunkPipeline) vkCmdUpdateBuffer(cmd, renderer.chunks.buffer, 0, sizeof(noChunks), noChunks);
  vk::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, compute,
                    readWrite | VK_ACCESS_2_SHADER_SAMPLED_READ_BIT); // the keys are read as texels too
  VkDescriptorBufferInfo keys = {renderer.visibility.buffer, 0, VK_WHOLE_SIZE};
  VkDescriptorBufferInfo tiles = {renderer.tiles.buffer, 0, VK_WHOLE_SIZE};
  VkDescriptorBufferInfo chunks = orStandIn(renderer, renderer.chunks);
  VkDescriptorBufferInfo probe = orStandIn(renderer, renderer.loopProbe);
  std::vector<VkWriteDescriptorSet> writes = strandTexelWrites(renderer);
  writes.push_back(vk::storageBufferWrite(gpu::kBindingRasterLoopProbe, &probe));
  writes.push_back(vk::storageBufferWrite(gpu::kBindingVisibility, &keys));
  writes.push_back(vk::storageBufferWrite(gpu::kBindingTiles, &tiles));
  writes.push_back(vk::storageBufferWrite(gpu::kBindingRasterChunks, &chunks));
  writes.push_back(vk::uniformTexelBufferWrite(gpu::kBindingVisibilityIn, &renderer.texelViews[5])); // keys' words
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.computeLayout, 0, uint32_t(writes.size()),
                               writes.data());
  pushDraw(cmd, renderer.computeLayout, VK_SHADER_STAGE_COMPUTE_BIT, draw, constants.headOccluder);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.rasterPipeline);
  // The shader loops over segments, so a group count within the device's limit covers them all; it
  // is a multiple of the interleave its groups take the segments in (rasterBlock).
  const uint32_t interleave = gpu::kRasterInterleave;
  uint32_t rows = std::min(vk::groupCount(vk::groupCount(draw.segmentCount, gpu::kRasterLocalSize), interleave),
                           context.properties.limits.maxComputeWorkGroupCount[0] / interleave);
  if (renderer.rasterGroupRows) rows = std::min(rows, renderer.rasterGroupRows);
  uint32_t groups = rows * interleave;
  vkCmdDispatch(cmd, groups, 1, 1);
  // The walks the raster pass deferred, where the device caps an invocation's loop passes.
  if (renderer.chunkPipeline) {
    vk::memoryBarrier(cmd, compute, readWrite, compute | VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT,
                      readWrite | VK_ACCESS_2_SHADER_SAMPLED_READ_BIT | VK_ACCESS_2_INDIRECT_COMMAND_READ_BIT);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.chunkPipeline);
    vkCmdDispatchIndirect(cmd, renderer.chunks.buffer, 0);
  }
  vk::memoryBarrier(cmd, compute, readWrite, compute, readWrite);
  pushDraw(cmd, renderer.computeLayout, VK_SHADER_STAGE_COMPUTE_BIT, draw, constants.headArea);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.listPipeline);
  vkCmdDispatch(cmd, 1, 1, 1);
  vk::memoryBarrier(cmd, compute, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, compute | VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT,
                    VK_ACCESS_2_SHADER_READ_BIT | VK_ACCESS_2_INDIRECT_COMMAND_READ_BIT);
}

// The compute rasterizer's last pass, after the head's render pass: shade the kept samples of the
// marked tiles over the head's and write the resolved image, left ready to copy.
void resolveStrands(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                    const DrawConstants& constants) {
  const RenderTarget& target = renderer.target;
  const VkImageLayout readOnly = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
  const VkPipelineStageFlags2 compute = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
  const VkAccessFlags2 readWrite = VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
  if (target.color.image)
    vk::imageBarrier(cmd, target.color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                     readOnly, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                     compute, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  if (hasHeadPass(target)) {
    vk::imageBarrier(cmd, target.depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                     readOnly,
                     VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                     VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, compute, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                     VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                     VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, compute, readWrite);
  } else { // no head pass: the resolve writes over the background
    clearResolved(cmd, target, VK_IMAGE_LAYOUT_GENERAL, compute, readWrite);
  }
  VkDescriptorBufferInfo material = {renderer.material.buffer, 0, VK_WHOLE_SIZE};
  VkDescriptorBufferInfo tiles = {renderer.tiles.buffer, 0, VK_WHOLE_SIZE};
  VkDescriptorBufferInfo probe = orStandIn(renderer, renderer.loopProbe);
  VkDescriptorImageInfo images[] = {{renderer.sampler, renderer.strandTexture.view, readOnly},
                                    {renderer.sampler, renderer.baseTexture.view, readOnly},
                                    {VK_NULL_HANDLE, target.depth.view, readOnly},
                                    {VK_NULL_HANDLE, target.resolved.view, VK_IMAGE_LAYOUT_GENERAL},
                                    {VK_NULL_HANDLE, target.color.view, readOnly}};
  std::vector<VkWriteDescriptorSet> writes = strandTexelWrites(renderer);
  for (VkWriteDescriptorSet write :
       {vk::uniformTexelBufferWrite(gpu::kBindingVisibilityIn, &renderer.texelViews[4]),
        vk::storageBufferWrite(gpu::kBindingTiles, &tiles),
        vk::storageBufferWrite(gpu::kBindingRasterLoopProbe, &probe),
        vk::uniformBufferWrite(gpu::kBindingMaterial, &material),
        vk::sampledImageWrite(gpu::kBindingStrandTexture, &images[0]),
        vk::sampledImageWrite(gpu::kBindingBaseTexture, &images[1]),
        vk::imageWrite(gpu::kBindingResolved, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, &images[3])})
    writes.push_back(write);
  if (hasHeadPass(target))
    writes.push_back(vk::imageWrite(gpu::kBindingHeadDepth, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, &images[2]));
  if (target.color.image)
    writes.push_back(vk::imageWrite(gpu::kBindingHeadColor, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, &images[4]));
  context.cmdPushDescriptorSet(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.computeLayout, 0, uint32_t(writes.size()),
                               writes.data());
  pushDraw(cmd, renderer.computeLayout, VK_SHADER_STAGE_COMPUTE_BIT, constants.draw, constants.headArea);
  if (renderer.resolvePipeline) { // the tiles that meet the head's area (none without a head pass)
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.resolvePipeline);
    vkCmdDispatchIndirect(cmd, renderer.tiles.buffer, 0); // the list pass wrote the marked tiles' count
  }
  if (renderer.headlessResolvePipeline) {
    // The other marked tiles, whose head samples are the background: other pixels of the same
    // image, which validation cannot tell apart, so after a barrier.
    vk::memoryBarrier(cmd, compute, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, compute,
                      VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, renderer.headlessResolvePipeline);
    vkCmdDispatchIndirect(cmd, renderer.tiles.buffer, offsetof(gpu::TilesHeader, headlessDispatch));
  }
  // The host reads the loop probe after the frame's fence.
  if (renderer.loopProbe.buffer) {
    vk::memoryBarrier(cmd, compute, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                      VK_ACCESS_2_HOST_READ_BIT);
  }
  vk::imageBarrier(cmd, target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_GENERAL,
                   VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, compute, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
}

} // namespace

std::vector<std::string> renderingParts(const StrandRenderer& renderer) {
  if (!renderer.rasterPipeline) return {};
  if (!hasHeadPass(renderer.target)) return {"raster", "resolve"};
  return {"raster", "head", "resolve"};
}

void recordRender(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                  const Simulation& simulation, const Scene& scene, const View& view, const glm::dmat4& headToWorld,
                  const PartTimestamps& parts) {
  VkRect2D area = headArea(renderer, scene, view, headToWorld);
  DrawConstants constants = {
      drawParams(renderer, scene, view), headOccluder(renderer, scene, view, headToWorld),
      glm::uvec4(area.offset.x, area.offset.y, area.offset.x + area.extent.width, area.offset.y + area.extent.height)};
  // After a part, once all its commands are done. Each is followed by a barrier before any draw:
  // llvmpipe takes a timestamp when it runs the draws queued with it, at its next flush (a barrier
  // is one), so one with draws queued after it would time them too (README, `strands bench`).
  uint32_t part = 0;
  auto partDone = [&] {
    if (parts.pool) vk::writeTimestamp(cmd, *parts.pool, parts.first + part++, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  };
  if (renderer.rasterPipeline) {
    rasterizeStrands(cmd, context, renderer, constants);
    partDone();
  }
  if (!hasHeadPass(renderer.target)) return resolveStrands(cmd, context, renderer, constants);
  beginTarget(cmd, renderer.target, area);
  pushDescriptors(cmd, context, renderer, simulation);
  VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  if (renderer.headPipeline) drawHead(cmd, renderer, scene, view, headToWorld, stages);
  if (renderer.strandPipeline) drawStrands(cmd, renderer, constants, stages);
  vkCmdEndRendering(cmd);
  if (renderer.rasterPipeline) {
    partDone();
    return resolveStrands(cmd, context, renderer, constants);
  }
  // The resolved image is copied to the host or blitted to the swapchain next.
  vk::imageBarrier(cmd, renderer.target.resolved.image, VK_IMAGE_ASPECT_COLOR_BIT,
                   VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                   VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                   VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
}

} // namespace hair
