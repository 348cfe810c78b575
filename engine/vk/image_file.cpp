// PNG through stb (Debian's libstb), and image readback.
#include "image_file.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>

namespace vk {

bool writePng(const std::string& path, const Rgba8Image& image, std::string& error) {
  std::string target = writeTarget(path);
  std::string temporary = temporaryFor(target);
  int ok = stbi_write_png(temporary.c_str(), int(image.width), int(image.height), 4, image.texels.data(),
                          int(image.width * 4));
  if (!ok) {
    error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(temporary.c_str());
    return false;
  }
  if (std::rename(temporary.c_str(), target.c_str()) != 0) {
    error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(temporary.c_str());
    return false;
  }
  return true;
}

std::string writeTarget(const std::string& path) {
  std::filesystem::path target = path;
  std::error_code error;
  // As many links as the kernel follows; a longer chain (or a loop) is left for the write to fail on.
  for (int links = 0; links < 40 && std::filesystem::is_symlink(target, error); ++links) {
    std::filesystem::path next = std::filesystem::read_symlink(target, error);
    if (error) break;
    target = next.is_absolute() ? next : target.parent_path() / next;
  }
  return target.string();
}

std::string temporaryFor(const std::string& target) {
  return target + ".partial-" + std::to_string(getpid());
}

bool readPng(const std::string& path, Rgba8Image& image, std::string& error) {
  int width = 0, height = 0, channels = 0;
  stbi_uc* pixels = stbi_load(path.c_str(), &width, &height, &channels, 4);
  if (!pixels) {
    error = path + ": cannot read PNG (" + stbi_failure_reason() + ")";
    return false;
  }
  image.width = uint32_t(width);
  image.height = uint32_t(height);
  image.texels.assign(pixels, pixels + size_t(width) * height * 4);
  stbi_image_free(pixels);
  return true;
}

Rgba8Image downloadImage(const Context& context, const Image& image) {
  Rgba8Image result;
  result.width = image.extent.width;
  result.height = image.extent.height;
  size_t size = size_t(result.width) * result.height * 4;
  Buffer readback = createHostBuffer(context, size, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  VkCommandBuffer cmd = beginOneTimeCommands(context);
  // Rendering in earlier submissions must finish before the copy reads the image.
  memoryBarrier(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, VK_ACCESS_2_MEMORY_WRITE_BIT,
                VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
  VkBufferImageCopy region = {};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {result.width, result.height, 1};
  vkCmdCopyImageToBuffer(cmd, image.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &region);
  // The host reads the copy after the wait.
  memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
  endOneTimeCommands(context, cmd);
  result.texels.assign(static_cast<uint8_t*>(readback.mapped), static_cast<uint8_t*>(readback.mapped) + size);
  destroyBuffer(context, readback);
  return result;
}

} // namespace vk
