// Resource creation and the barrier helpers.
#include "resources.h"

#include "check.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace vk {
namespace {

uint32_t findMemoryType(const Context& context, uint32_t typeBits, VkMemoryPropertyFlags wanted) {
  for (uint32_t i = 0; i < context.memory.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (context.memory.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  std::fprintf(stderr, "no Vulkan memory type with properties 0x%x\n", wanted);
  std::abort();
}

VkDeviceMemory allocate(const Context& context, VkMemoryRequirements requirements, VkMemoryPropertyFlags wanted) {
  VkMemoryAllocateInfo info = {VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = requirements.size;
  info.memoryTypeIndex = findMemoryType(context, requirements.memoryTypeBits, wanted);
  VkDeviceMemory memory;
  VK_CHECK(vkAllocateMemory(context.device, &info, nullptr, &memory));
  return memory;
}

Buffer createBuffer(const Context& context, VkDeviceSize size, VkBufferUsageFlags usage,
                    VkMemoryPropertyFlags properties) {
  Buffer buffer;
  buffer.size = size;
  VkBufferCreateInfo info = {VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size > 0 ? size : 4; // Vulkan forbids empty buffers; an empty scene binds a stub
  info.usage = usage;
  VK_CHECK(vkCreateBuffer(context.device, &info, nullptr, &buffer.buffer));
  VkMemoryRequirements requirements;
  vkGetBufferMemoryRequirements(context.device, buffer.buffer, &requirements);
  buffer.memory = allocate(context, requirements, properties);
  VK_CHECK(vkBindBufferMemory(context.device, buffer.buffer, buffer.memory, 0));
  if (properties & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)
    VK_CHECK(vkMapMemory(context.device, buffer.memory, 0, VK_WHOLE_SIZE, 0, &buffer.mapped));
  return buffer;
}

} // namespace

Buffer createDeviceBuffer(const Context& context, VkDeviceSize size, VkBufferUsageFlags usage) {
  return createBuffer(context, size, usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                      VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
}

Buffer createHostBuffer(const Context& context, VkDeviceSize size, VkBufferUsageFlags usage) {
  return createBuffer(context, size, usage, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
}

void destroyBuffer(const Context& context, Buffer& buffer) {
  vkDestroyBuffer(context.device, buffer.buffer, nullptr);
  vkFreeMemory(context.device, buffer.memory, nullptr);
  buffer = Buffer{};
}

VkBufferView createTexelView(const Context& context, const Buffer& buffer, VkFormat format) {
  if (!buffer.buffer) return VK_NULL_HANDLE;
  VkBufferViewCreateInfo info = {VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  info.buffer = buffer.buffer;
  info.format = format;
  info.range = VK_WHOLE_SIZE;
  VkBufferView view = VK_NULL_HANDLE;
  VK_CHECK(vkCreateBufferView(context.device, &info, nullptr, &view));
  return view;
}

void uploadBuffer(const Context& context, const Buffer& buffer, const void* data, size_t size) {
  if (size == 0) return;
  Buffer staging = createHostBuffer(context, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  std::memcpy(staging.mapped, data, size);
  VkCommandBuffer cmd = beginOneTimeCommands(context);
  VkBufferCopy region = {0, 0, size};
  vkCmdCopyBuffer(cmd, staging.buffer, buffer.buffer, 1, &region);
  // The upload must land before any later submission reads or writes the buffer.
  memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT,
                VK_ACCESS_2_MEMORY_READ_BIT | VK_ACCESS_2_MEMORY_WRITE_BIT);
  endOneTimeCommands(context, cmd);
  destroyBuffer(context, staging);
}

std::vector<uint8_t> downloadBuffer(const Context& context, const Buffer& buffer) {
  std::vector<uint8_t> bytes(buffer.size);
  if (buffer.size == 0) return bytes;
  Buffer readback = createHostBuffer(context, buffer.size, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  VkCommandBuffer cmd = beginOneTimeCommands(context);
  // Earlier submissions' shader writes must be visible to the copy.
  memoryBarrier(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, VK_ACCESS_2_MEMORY_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                VK_ACCESS_2_TRANSFER_READ_BIT);
  VkBufferCopy region = {0, 0, buffer.size};
  vkCmdCopyBuffer(cmd, buffer.buffer, readback.buffer, 1, &region);
  // The host reads the copy after the wait.
  memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                VK_ACCESS_2_HOST_READ_BIT);
  endOneTimeCommands(context, cmd);
  std::memcpy(bytes.data(), readback.mapped, buffer.size);
  destroyBuffer(context, readback);
  return bytes;
}

Image createImage(const Context& context, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage,
                  VkSampleCountFlagBits samples) {
  Image image;
  image.format = format;
  image.extent = {width, height};
  VkImageCreateInfo info = {VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = samples;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VK_CHECK(vkCreateImage(context.device, &info, nullptr, &image.image));
  VkMemoryRequirements requirements;
  vkGetImageMemoryRequirements(context.device, image.image, &requirements);
  image.memory = allocate(context, requirements, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  VK_CHECK(vkBindImageMemory(context.device, image.image, image.memory, 0));

  bool depth = format == VK_FORMAT_D32_SFLOAT;
  VkImageViewCreateInfo viewInfo = {VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  viewInfo.image = image.image;
  viewInfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
  viewInfo.format = format;
  viewInfo.subresourceRange = {VkImageAspectFlags(depth ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT), 0, 1,
                               0, 1};
  VK_CHECK(vkCreateImageView(context.device, &viewInfo, nullptr, &image.view));
  return image;
}

void destroyImage(const Context& context, Image& image) {
  vkDestroyImageView(context.device, image.view, nullptr);
  vkDestroyImage(context.device, image.image, nullptr);
  vkFreeMemory(context.device, image.memory, nullptr);
  image = Image{};
}

void uploadImageRgba8(const Context& context, const Image& image, const uint8_t* texels) {
  size_t size = size_t(image.extent.width) * image.extent.height * 4;
  Buffer staging = createHostBuffer(context, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  std::memcpy(staging.mapped, texels, size);
  VkCommandBuffer cmd = beginOneTimeCommands(context);
  // Discard the undefined contents and make the image a copy destination.
  imageBarrier(cmd, image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
               VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
               VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
  VkBufferImageCopy region = {};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {image.extent.width, image.extent.height, 1};
  vkCmdCopyBufferToImage(cmd, staging.buffer, image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  // Fragment shaders of later submissions sample it.
  imageBarrier(cmd, image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  endOneTimeCommands(context, cmd);
  destroyBuffer(context, staging);
}

VkSampler createLinearRepeatSampler(const Context& context) {
  VkSamplerCreateInfo info = {VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  info.magFilter = VK_FILTER_LINEAR;
  info.minFilter = VK_FILTER_LINEAR;
  info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  info.addressModeU = VK_SAMPLER_ADDRESS_MODE_REPEAT;
  info.addressModeV = VK_SAMPLER_ADDRESS_MODE_REPEAT;
  info.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
  VkSampler sampler;
  VK_CHECK(vkCreateSampler(context.device, &info, nullptr, &sampler));
  return sampler;
}

void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
  VkMemoryBarrier2 barrier = {VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
  barrier.srcStageMask = srcStage;
  barrier.srcAccessMask = srcAccess;
  barrier.dstStageMask = dstStage;
  barrier.dstAccessMask = dstAccess;
  VkDependencyInfo dependency = {VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dependency.memoryBarrierCount = 1;
  dependency.pMemoryBarriers = &barrier;
  vkCmdPipelineBarrier2(cmd, &dependency);
}

void bufferBarrier(VkCommandBuffer cmd, VkBuffer buffer, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
  VkBufferMemoryBarrier2 barrier = {VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
  barrier.srcStageMask = srcStage;
  barrier.srcAccessMask = srcAccess;
  barrier.dstStageMask = dstStage;
  barrier.dstAccessMask = dstAccess;
  barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.buffer = buffer;
  barrier.size = VK_WHOLE_SIZE;
  VkDependencyInfo dependency = {VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dependency.bufferMemoryBarrierCount = 1;
  dependency.pBufferMemoryBarriers = &barrier;
  vkCmdPipelineBarrier2(cmd, &dependency);
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout oldLayout,
                  VkImageLayout newLayout, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                  VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
  VkImageMemoryBarrier2 barrier = {VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
  barrier.srcStageMask = srcStage;
  barrier.srcAccessMask = srcAccess;
  barrier.dstStageMask = dstStage;
  barrier.dstAccessMask = dstAccess;
  barrier.oldLayout = oldLayout;
  barrier.newLayout = newLayout;
  barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.image = image;
  barrier.subresourceRange = {aspect, 0, 1, 0, 1};
  VkDependencyInfo dependency = {VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dependency.imageMemoryBarrierCount = 1;
  dependency.pImageMemoryBarriers = &barrier;
  vkCmdPipelineBarrier2(cmd, &dependency);
}

} // namespace vk
