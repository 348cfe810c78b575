// The strand renderer: the head (a procedural sphere or a glTF mesh) drawn opaque, then every
// segment of the simulation's buffers expanded into a camera-facing quad and shaded with
// Scheuermann's model, into an MSAA target (where the device offers it) resolved to an RGBA8 image
// ready to copy. The quads come from the geometry shader or the vertex shader through
// fixed-function rasterization, or from the compute rasterizer (strands_raster.comp.glsl and
// strands_resolve.comp.glsl), which keeps the nearest segment per sample and shades each once per
// pixel. Its pipelines and buffers are the plan's.
#pragma once
#include "mesh.h"
#include "plan.h"
#include "scene.h"
#include "simulation.h"
#include "strands.h"

#include "../vk/pipeline.h"
#include "../vk/resources.h"
#include "../vk/timestamps.h"

#include <string>
#include <vector>

namespace hair {

struct RenderTarget {
  vk::Image color;    // multisampled (or the resolved image itself at one sample)
  vk::Image depth;
  vk::Image resolved; // RGBA8, left in TRANSFER_SRC_OPTIMAL after each frame
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
  bool computeResolve = false; // the compute rasterizer reads colour and depth and writes `resolved`
};

struct StrandRenderer {
  VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE; // shared by both pipelines
  VkPipeline strandPipeline = VK_NULL_HANDLE;
  VkPipeline headPipeline = VK_NULL_HANDLE;                // sphere or mesh, per the plan
  VkDescriptorSetLayout computeSetLayout = VK_NULL_HANDLE; // the compute rasterizer's three pipelines
  VkPipelineLayout computeLayout = VK_NULL_HANDLE;
  VkPipeline rasterPipeline = VK_NULL_HANDLE;
  VkPipeline chunkPipeline = VK_NULL_HANDLE; // the raster pass's deferred walks
  VkPipeline listPipeline = VK_NULL_HANDLE;
  VkPipeline resolvePipeline = VK_NULL_HANDLE;
  VkPipeline headlessResolvePipeline = VK_NULL_HANDLE; // with MSAA: the tiles away from the head's area
  vk::Buffer visibility; // a 64-bit key per sample, cleared every frame
  vk::Buffer tiles;      // the tiles the raster pass marks (shared.h TilesHeader), cleared every frame
  vk::Buffer chunks;     // the walks it defers (shared.h RasterChunksHeader), emptied every frame
  vk::Buffer loopProbe;  // createLoopProbe's, where the device caps an invocation's loop passes
  uint32_t walkBudget = 0; // DrawParams::walkBudget: 3/4 of the device's loop-pass limit, or 0
  // Texel views the compute rasterizer reads through: positions, tangents, attributes, segment
  // indices, the visibility keys (RG32UI, for the resolve) and their 32-bit words (R32UI, for the
  // raster pass's depth reads: one channel is one gather on llvmpipe).
  VkBufferView texelViews[6] = {};
  vk::Buffer meshPositions;
  vk::Buffer meshNormals;
  vk::Buffer meshIndices;
  uint32_t meshIndexCount = 0;
  HeadShape head = HeadShape::None;
  glm::dvec3 meshLow{0.0}, meshHigh{0.0}; // a mesh head's box in head space (meshBounds)
  bool wholeHeadArea = false;             // for tests: the head pass over the whole target always (headArea)
  // For tests: the ball the strands' passes cull behind, as a share of the largest inside the sphere
  // head (renderer.cpp headOccluder): 0 culls nothing, and over 1 culls strands that show.
  double headOcclusion = 1.0;
  // For tests: false draws the sphere head's facets that face away from the eye too (drawHead).
  bool cullHeadBackFaces = true;
  // For tests: at most this many of the raster pass's workgroups, in multiples of kRasterInterleave
  // (0: as many as the segments need, within the device's limit), so that its invocations loop.
  uint32_t rasterGroupRows = 0;
  vk::Buffer indices;
  vk::Buffer attributes;
  vk::Buffer material;
  vk::Image strandTexture;
  vk::Image baseTexture;
  VkSampler sampler = VK_NULL_HANDLE;
  uint32_t indexCount = 0;
  Expansion expansion = Expansion::Geometry;
  uint32_t strandCount = 0;
  RenderTarget target;
};

// The compute rasterizer reads the simulation's positions and tangents through views it makes.
StrandRenderer createRenderer(const vk::Context& context, const FramePlan& plan, const StrandSet& set,
                              const Mesh& headMesh, const Scene& scene, const Simulation& simulation);
void destroyRenderer(const vk::Context& context, StrandRenderer& renderer);

// The camera's view-projection (Vulkan clip space: y down, depth 0..1) for an image of this size.
glm::mat4 viewProjection(const Camera& camera, uint32_t width, uint32_t height);

struct View {
  glm::dvec3 eye;
  glm::mat4 viewProjection;
};

// The pixels the head pass renders. With the compute rasterizer at more than one sample only the
// head's own samples are read back, so the pass renders the bounds of the head's outline (a
// sphere's own; a mesh's box projected), a pixel wider each way (a 1x1 corner where no head shows;
// the whole target where the head reaches behind the eye), and the resolve takes the background
// elsewhere: clearing and resolving every sample of the target was about a third of a one-strand
// frame on lavapipe. Otherwise the whole target; none where the frame has no head pass
// (headPassFree).
VkRect2D headArea(const StrandRenderer& renderer, const Scene& scene, const View& view, const glm::dmat4& headToWorld);

// The ball the strands' passes cull behind (shared.h DrawParams, strand_quad.glsl hiddenByHead):
// xyz its centre, w its radius, inside the head; a radius of 0 where none may cull.
glm::vec4 headOccluder(const StrandRenderer& renderer, const Scene& scene, const View& view,
                       const glm::dmat4& headToWorld);

// Whether the sphere head lies wholly beyond the near plane, so that the eye is outside it and the
// near plane clips none of its facets away (false for a mesh head or none): then the facets that
// face the eye hide the others, and the ball headOccluder gives hides what lies behind it.
bool headWhollyBeyondNearPlane(const StrandRenderer& renderer, const Scene& scene, const View& view,
                               const glm::dmat4& headToWorld);

// The passes of a frame's rendering that its timestamps tell apart, in order. The compute
// rasterizer's: "raster" (the keys' and tiles' clears, the raster and chunk passes, the tile list),
// "head" (the head's render pass, where the frame has one) and "resolve". The geometry and vertex
// shaders draw the head and the strands in one render pass, which is not parted: none.
std::vector<std::string> renderingParts(const StrandRenderer& renderer);
constexpr uint32_t kMostRenderingParts = 3;

// Where recordRender writes a timestamp after each of renderingParts' passes but the last: queries
// `first` onwards of `pool`.
struct PartTimestamps {
  const vk::TimestampPool* pool = nullptr;
  uint32_t first = 0;
};

// Records one frame into the renderer's target. The head is drawn at `headToWorld`. With `parts`,
// the passes are timed apart (renderingParts).
void recordRender(VkCommandBuffer cmd, const vk::Context& context, const StrandRenderer& renderer,
                  const Simulation& simulation, const Scene& scene, const View& view, const glm::dmat4& headToWorld,
                  const PartTimestamps& parts = {});

} // namespace hair
