// The Vulkan instance, the validation messenger and the device: one graphics+compute queue,
// Vulkan 1.3 with synchronization2 and dynamic rendering, push descriptors, geometry shaders, and
// 64-bit buffer atomics where the device has them.
// Device choice prefers a discrete GPU, accepts a CPU device (lavapipe), and obeys --device N.
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vk {

struct ContextOptions {
  bool validate = false;            // validation layer with synchronization validation
  int deviceIndex = -1;             // -1: choose; else the index in vkEnumeratePhysicalDevices
  std::vector<const char*> instanceExtensions; // e.g. what GLFW needs for a surface
  bool swapchain = false;           // enable VK_KHR_swapchain on the device
};

struct Context {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queueFamily = 0;
  uint32_t timestampValidBits = 64;
  VkCommandPool commandPool = VK_NULL_HANDLE; // for one-time and per-frame command buffers
  VkPhysicalDeviceProperties properties = {};
  VkPhysicalDeviceMemoryProperties memory = {};
  std::string deviceName;
  std::string driverName; // driver name and info, e.g. "llvmpipe (Mesa 22.3.6)"
  VkSampleCountFlags colorDepthSampleCounts = VK_SAMPLE_COUNT_1_BIT; // MSAA counts usable with depth
  bool bufferInt64Atomics = false; // shaderInt64 and shaderBufferInt64Atomics, enabled (compute rasterizer)
  // llvmpipe (lavapipe) ends every loop of a shader invocation, silently, once that invocation has
  // made this many loop passes in all loops together (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS,
  // 65535 in Mesa 22.3); 0 where no such limit is known. The simulation and the compute rasterizer
  // split their work under it, and check with a loop probe (shaders/loop_probe.glsl) that they did.
  uint32_t loopPassLimit = 0;
  PFN_vkCmdPushDescriptorSetKHR cmdPushDescriptorSet = nullptr;
};

// Creates the instance (and messenger when validating). Returns false with a message on failure.
bool createInstance(Context& context, const ContextOptions& options, std::string& error);
// Picks and creates the device. `surface` may be VK_NULL_HANDLE; if set, the queue must present to it.
bool createDevice(Context& context, const ContextOptions& options, VkSurfaceKHR surface, std::string& error);
void destroyContext(Context& context);

// The highest sample count the device offers for colour with depth that is at most `wanted`.
VkSampleCountFlagBits samplesAtMost(const Context& context, uint32_t wanted);

// Validation warnings and errors counted since the last reset (loader and info messages ignored).
uint32_t validationMessageCount();
void resetValidationMessageCount();

// A one-time command buffer, submitted and waited for.
VkCommandBuffer beginOneTimeCommands(const Context& context);
void endOneTimeCommands(const Context& context, VkCommandBuffer commandBuffer);

} // namespace vk
