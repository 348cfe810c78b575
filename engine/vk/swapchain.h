// A FIFO swapchain of UNORM images that the frame's resolved image is blitted into.
#pragma once
#include "context.h"

#include <vector>

namespace vk {

struct Swapchain {
  VkSwapchainKHR swapchain = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkExtent2D extent = {};
  std::vector<VkImage> images;
};

// Creates (or re-creates, retiring `old`) a swapchain for `surface` at the window's size.
Swapchain createSwapchain(const Context& context, VkSurfaceKHR surface, uint32_t width, uint32_t height,
                          VkSwapchainKHR old = VK_NULL_HANDLE);
void destroySwapchain(const Context& context, Swapchain& swapchain);

} // namespace vk
