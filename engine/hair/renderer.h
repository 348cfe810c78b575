// The strand renderer: the head (a procedural sphere or a glTF mesh) drawn opaque, then every
// segment of the simulation's buffers expanded into a camera-facing quad by the geometry shader and
// shaded with Scheuermann's model, into an MSAA target (where the device offers it) resolved to an
// RGBA8 image ready to copy. Its pipelines and buffers are the plan's.
#pragma once
#include "mesh.h"
#include "plan.h"
#include "scene.h"
#include "simulation.h"
#include "strands.h"

#include "../vk/pipeline.h"
#include "../vk/resources.h"

namespace hair {

struct RenderTarget {
  vk::Image color;    // multisampled (or the resolved image itself at one sample)
  vk::Image depth;
  vk::Image resolved; // RGBA8, left in TRANSFER_SRC_OPTIMAL after each frame
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
};

struct StrandRenderer {
  VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE; // shared by both pipelines
  VkPipeline strandPipeline = VK_NULL_HANDLE;
  VkPipeline headPipeline = VK_NULL_HANDLE; // sphere or mesh, per the plan
  vk::Buffer meshPositions;
  vk::Buffer meshNormals;
  vk::Buffer meshIndices;
  uint32_t meshIndexCount = 0;
  HeadShape head = HeadShape::None;
  vk::Buffer indices;
  vk::Buffer attributes;
  vk::Buffer material;
  vk::Image strandTexture;
  vk::Image baseTexture;
  VkSampler sampler = VK_NULL_HANDLE;
  uint32_t indexCount = 0;
  bool vertexExpansion = false; // quads from the vertex shader instead of the geometry shader
  uint32_t strandCount = 0;
  RenderTarget target;
};

StrandRenderer createRenderer(const vk::Context& context, const FramePlan& plan, const StrandSet& set,
                              const Mesh& headMesh, const Scene& scene);
void destroyRenderer(const vk::Context& context, StrandRenderer& renderer);

// The camera's view-projection (Vulkan clip space: y down, depth 0..1) for an image of this size.
glm::mat4 viewProjection(const Camera& camera, uint32_t width, uint32_t height);

struct View {
  glm::dvec3 eye;
  glm::mat4 viewProjection;
};

// Records one frame into the renderer's target. The head is drawn at `headToWorld`.
void recordRender(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                  const Simulation& simulation, const Scene& scene, const View& view,
                  const glm::dmat4& headToWorld);

} // namespace hair
