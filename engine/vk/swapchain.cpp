// Swapchain creation. UNORM formats are preferred so the blit copies the rendered values unchanged.
#include "swapchain.h"

#include "check.h"

#include <algorithm>

namespace vk {

Swapchain createSwapchain(const Context& context, VkSurfaceKHR surface, uint32_t width, uint32_t height,
                          VkSwapchainKHR old) {
  Swapchain swapchain;
  VkSurfaceCapabilitiesKHR capabilities;
  VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(context.physicalDevice, surface, &capabilities));
  uint32_t formatCount = 0;
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(context.physicalDevice, surface, &formatCount, nullptr));
  std::vector<VkSurfaceFormatKHR> formats(formatCount);
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(context.physicalDevice, surface, &formatCount, formats.data()));
  VkSurfaceFormatKHR chosen = formats[0];
  for (const VkSurfaceFormatKHR& format : formats)
    if (format.format == VK_FORMAT_B8G8R8A8_UNORM || format.format == VK_FORMAT_R8G8B8A8_UNORM) chosen = format;

  VkExtent2D extent = capabilities.currentExtent;
  if (extent.width == 0xFFFFFFFFu) {
    extent.width = std::clamp(width, capabilities.minImageExtent.width, capabilities.maxImageExtent.width);
    extent.height = std::clamp(height, capabilities.minImageExtent.height, capabilities.maxImageExtent.height);
  }
  uint32_t imageCount = capabilities.minImageCount + 1;
  if (capabilities.maxImageCount > 0) imageCount = std::min(imageCount, capabilities.maxImageCount);

  VkSwapchainCreateInfoKHR info = {VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  info.surface = surface;
  info.minImageCount = imageCount;
  info.imageFormat = chosen.format;
  info.imageColorSpace = chosen.colorSpace;
  info.imageExtent = extent;
  info.imageArrayLayers = 1;
  info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = capabilities.currentTransform;
  info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  info.presentMode = VK_PRESENT_MODE_FIFO_KHR;
  info.clipped = VK_TRUE;
  info.oldSwapchain = old;
  VK_CHECK(vkCreateSwapchainKHR(context.device, &info, nullptr, &swapchain.swapchain));
  swapchain.format = chosen.format;
  swapchain.extent = extent;
  uint32_t count = 0;
  VK_CHECK(vkGetSwapchainImagesKHR(context.device, swapchain.swapchain, &count, nullptr));
  swapchain.images.resize(count);
  VK_CHECK(vkGetSwapchainImagesKHR(context.device, swapchain.swapchain, &count, swapchain.images.data()));
  return swapchain;
}

void destroySwapchain(const Context& context, Swapchain& swapchain) {
  vkDestroySwapchainKHR(context.device, swapchain.swapchain, nullptr);
  swapchain = Swapchain{};
}

} // namespace vk
