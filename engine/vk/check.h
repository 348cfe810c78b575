// VK_CHECK and its variants. They stay on in Release: a failed Vulkan call prints the file, the
// line, the call and the result's name, then aborts (a broken device state is not recoverable).
#pragma once
#include <vulkan/vulkan.h>

namespace vk {

const char* resultName(VkResult result);
[[noreturn]] void checkFailed(const char* call, VkResult result, const char* file, int line);

} // namespace vk

#define VK_CHECK(call)                                                                          \
  do {                                                                                          \
    VkResult result_ = (call);                                                                  \
    if (result_ != VK_SUCCESS) vk::checkFailed(#call, result_, __FILE__, __LINE__);             \
  } while (0)

// Presentation may also report a swapchain that no longer matches the window.
#define VK_CHECK_SWAPCHAIN(call)                                                                \
  do {                                                                                          \
    VkResult result_ = (call);                                                                  \
    if (result_ != VK_SUCCESS && result_ != VK_SUBOPTIMAL_KHR && result_ != VK_ERROR_OUT_OF_DATE_KHR) \
      vk::checkFailed(#call, result_, __FILE__, __LINE__);                                      \
  } while (0)

// Query results may be not ready yet when asked without waiting.
#define VK_CHECK_QUERY(call)                                                                    \
  do {                                                                                          \
    VkResult result_ = (call);                                                                  \
    if (result_ != VK_SUCCESS && result_ != VK_NOT_READY) vk::checkFailed(#call, result_, __FILE__, __LINE__); \
  } while (0)
