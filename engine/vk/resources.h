// Buffers, images, samplers, the three sync2 barrier helpers, and staged upload and readback.
// Each resource owns one memory allocation: a sample's handful of buffers needs no allocator.
#pragma once
#include "context.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vk {

struct Buffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr; // set for host-visible buffers
};

struct Image {
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkExtent2D extent = {};
};

// Device-local buffer (written by uploadBuffer or the GPU).
Buffer createDeviceBuffer(const Context& context, VkDeviceSize size, VkBufferUsageFlags usage);
// Host-visible, coherent, persistently mapped buffer (staging, readback, small uniforms).
Buffer createHostBuffer(const Context& context, VkDeviceSize size, VkBufferUsageFlags usage);
void destroyBuffer(const Context& context, Buffer& buffer);
// A texel view of the whole buffer (VK_NULL_HANDLE for no buffer); destroy with vkDestroyBufferView.
VkBufferView createTexelView(const Context& context, const Buffer& buffer, VkFormat format);

// Copies `size` bytes into a device buffer through a staging buffer, and waits.
void uploadBuffer(const Context& context, const Buffer& buffer, const void* data, size_t size);
// Copies a device buffer back to the host, and waits (tests and diagnostics only).
std::vector<uint8_t> downloadBuffer(const Context& context, const Buffer& buffer);

Image createImage(const Context& context, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage,
                  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT);
void destroyImage(const Context& context, Image& image);
// Uploads tightly packed RGBA8 texels and leaves the image in SHADER_READ_ONLY_OPTIMAL.
void uploadImageRgba8(const Context& context, const Image& image, const uint8_t* texels);

VkSampler createLinearRepeatSampler(const Context& context);

// The three barriers the engine uses (synchronization2).
void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess);
void bufferBarrier(VkCommandBuffer cmd, VkBuffer buffer, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess);
void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout oldLayout,
                  VkImageLayout newLayout, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                  VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess);

} // namespace vk
