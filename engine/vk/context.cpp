// Instance, validation counter and device choice. The messenger prints every validation warning or
// error and counts it, so a test or `--validate` run can fail on any of them.
#include "context.h"

#include "check.h"

#include <atomic>
#include <cstdio>
#include <cstring>

namespace vk {
namespace {

std::atomic<uint32_t> gValidationMessages{0};

VKAPI_ATTR VkBool32 VKAPI_CALL onDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT types,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data, void*) {
  bool counted = (types & (VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                           VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT)) != 0 &&
                 severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
  if (counted) {
    ++gValidationMessages;
    std::fprintf(stderr, "validation %s: %s\n",
                 severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning",
                 data->pMessage);
  }
  return VK_FALSE;
}

bool hasLayer(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  for (const VkLayerProperties& layer : layers)
    if (std::strcmp(layer.layerName, name) == 0) return true;
  return false;
}

bool hasDeviceExtension(VkPhysicalDevice device, const char* name) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data());
  for (const VkExtensionProperties& extension : extensions)
    if (std::strcmp(extension.extensionName, name) == 0) return true;
  return false;
}

// The first queue family with graphics and compute (and presentation to `surface`, if given).
int findQueueFamily(VkPhysicalDevice device, VkSurfaceKHR surface) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  for (uint32_t i = 0; i < count; ++i) {
    VkQueueFlags needed = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    if ((families[i].queueFlags & needed) != needed || families[i].timestampValidBits == 0) continue;
    VkBool32 present = VK_TRUE;
    if (surface) vkGetPhysicalDeviceSurfaceSupportKHR(device, i, surface, &present);
    if (present) return int(i);
  }
  return -1;
}

// Why `device` cannot run Strands, or an empty string when it can.
std::string unsuitableReason(VkPhysicalDevice device, VkSurfaceKHR surface, bool swapchain) {
  VkPhysicalDeviceProperties properties;
  vkGetPhysicalDeviceProperties(device, &properties);
  if (properties.apiVersion < VK_API_VERSION_1_3) return "needs Vulkan 1.3";
  VkPhysicalDeviceFeatures features;
  vkGetPhysicalDeviceFeatures(device, &features);
  if (!features.geometryShader) return "has no geometry shaders";
  if (!hasDeviceExtension(device, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME)) return "has no VK_KHR_push_descriptor";
  if (swapchain && !hasDeviceExtension(device, VK_KHR_SWAPCHAIN_EXTENSION_NAME)) return "has no swapchain";
  if (findQueueFamily(device, surface) < 0) return "has no graphics+compute queue with timestamps";
  return "";
}

int typeRank(VkPhysicalDeviceType type) {
  switch (type) {
  case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
  case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
  case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
  case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
  default: return 4;
  }
}

bool pickPhysicalDevice(Context& context, const ContextOptions& options, VkSurfaceKHR surface,
                        std::string& error) {
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(context.instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(context.instance, &count, devices.data());
  if (count == 0) {
    error = "no Vulkan device found (on Debian, install mesa-vulkan-drivers for lavapipe)";
    return false;
  }
  if (options.deviceIndex >= 0) {
    if (uint32_t(options.deviceIndex) >= count) {
      error = "--device: no device " + std::to_string(options.deviceIndex) + " (found " +
              std::to_string(count) + ", numbered from 0)";
      return false;
    }
    VkPhysicalDevice device = devices[options.deviceIndex];
    std::string reason = unsuitableReason(device, surface, options.swapchain);
    if (!reason.empty()) {
      error = "--device " + std::to_string(options.deviceIndex) + ": " + reason;
      return false;
    }
    context.physicalDevice = device;
    return true;
  }
  int bestRank = 1 << 30;
  std::string reasons;
  for (VkPhysicalDevice device : devices) {
    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(device, &properties);
    std::string reason = unsuitableReason(device, surface, options.swapchain);
    if (!reason.empty()) {
      reasons += std::string(" ") + properties.deviceName + " " + reason + ";";
      continue;
    }
    if (typeRank(properties.deviceType) < bestRank) {
      bestRank = typeRank(properties.deviceType);
      context.physicalDevice = device;
    }
  }
  if (!context.physicalDevice) error = "no suitable Vulkan device:" + reasons;
  return context.physicalDevice != VK_NULL_HANDLE;
}

VkSampleCountFlagBits highestSampleCount(VkSampleCountFlags flags, uint32_t limit) {
  for (uint32_t samples = limit; samples > 1; samples /= 2)
    if (flags & samples) return VkSampleCountFlagBits(samples);
  return VK_SAMPLE_COUNT_1_BIT;
}

} // namespace

uint32_t validationMessageCount() { return gValidationMessages.load(); }

VkSampleCountFlagBits samplesAtMost(const Context& context, uint32_t wanted) {
  return highestSampleCount(context.colorDepthSampleCounts, wanted);
}
void resetValidationMessageCount() { gValidationMessages = 0; }

bool createInstance(Context& context, const ContextOptions& options, std::string& error) {
  const char* validationLayer = "VK_LAYER_KHRONOS_validation";
  if (options.validate && !hasLayer(validationLayer)) {
    error = "--validate: the layer VK_LAYER_KHRONOS_validation is not installed "
            "(on Debian: vulkan-validationlayers)";
    return false;
  }
  std::vector<const char*> extensions = options.instanceExtensions;
  if (options.validate) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);

  VkApplicationInfo app = {VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "strands";
  app.apiVersion = VK_API_VERSION_1_3;

  VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkValidationFeaturesEXT features = {VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = enables;

  VkDebugUtilsMessengerCreateInfoEXT messengerInfo = {VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  messengerInfo.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                  VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messengerInfo.pfnUserCallback = onDebugMessage;
  features.pNext = &messengerInfo; // also reports messages from instance creation itself

  VkInstanceCreateInfo info = {VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pNext = options.validate ? &features : nullptr;
  info.pApplicationInfo = &app;
  info.enabledLayerCount = options.validate ? 1 : 0;
  info.ppEnabledLayerNames = &validationLayer;
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VkResult result = vkCreateInstance(&info, nullptr, &context.instance);
  if (result != VK_SUCCESS) {
    error = std::string("cannot create a Vulkan 1.3 instance (") + resultName(result) +
            "); on Debian install libvulkan1 and mesa-vulkan-drivers";
    return false;
  }
  if (options.validate) {
    auto create = PFN_vkCreateDebugUtilsMessengerEXT(
        vkGetInstanceProcAddr(context.instance, "vkCreateDebugUtilsMessengerEXT"));
    VK_CHECK(create(context.instance, &messengerInfo, nullptr, &context.messenger));
  }
  return true;
}

bool createDevice(Context& context, const ContextOptions& options, VkSurfaceKHR surface, std::string& error) {
  if (!pickPhysicalDevice(context, options, surface, error)) return false;
  VkPhysicalDevice physical = context.physicalDevice;
  vkGetPhysicalDeviceProperties(physical, &context.properties);
  vkGetPhysicalDeviceMemoryProperties(physical, &context.memory);
  context.queueFamily = uint32_t(findQueueFamily(physical, surface));
  uint32_t familyCount = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &familyCount, nullptr);
  std::vector<VkQueueFamilyProperties> families(familyCount);
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &familyCount, families.data());
  context.timestampValidBits = families[context.queueFamily].timestampValidBits;

  VkPhysicalDeviceDriverProperties driver = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties2 properties2 = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  properties2.pNext = &driver;
  vkGetPhysicalDeviceProperties2(physical, &properties2);
  context.deviceName = context.properties.deviceName;
  context.driverName = std::string(driver.driverName) + " " + driver.driverInfo;
  context.loopPassLimit = driver.driverID == VK_DRIVER_ID_MESA_LLVMPIPE ? 65535u : 0u;
  const VkPhysicalDeviceLimits& limits = context.properties.limits;
  context.colorDepthSampleCounts = limits.framebufferColorSampleCounts & limits.framebufferDepthSampleCounts;

  float priority = 1.0f;
  VkDeviceQueueCreateInfo queueInfo = {VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queueInfo.queueFamilyIndex = context.queueFamily;
  queueInfo.queueCount = 1;
  queueInfo.pQueuePriorities = &priority;

  VkPhysicalDeviceVulkan12Features supported12 = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceFeatures2 supported = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  supported.pNext = &supported12;
  vkGetPhysicalDeviceFeatures2(physical, &supported);
  context.bufferInt64Atomics = supported.features.shaderInt64 && supported12.shaderBufferInt64Atomics;

  VkPhysicalDeviceVulkan12Features features12 = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  features12.shaderBufferInt64Atomics = context.bufferInt64Atomics;
  VkPhysicalDeviceVulkan13Features features13 = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  features13.pNext = &features12;
  features13.synchronization2 = VK_TRUE;
  features13.dynamicRendering = VK_TRUE;
  features13.maintenance4 = VK_TRUE; // glslang emits LocalSizeId for local_size_x_id
  VkPhysicalDeviceFeatures2 features = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  features.pNext = &features13;
  features.features.geometryShader = VK_TRUE;
  features.features.shaderInt64 = context.bufferInt64Atomics;

  std::vector<const char*> extensions = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
  if (options.swapchain) extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);

  VkDeviceCreateInfo info = {VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  info.pNext = &features;
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queueInfo;
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VK_CHECK(vkCreateDevice(physical, &info, nullptr, &context.device));
  vkGetDeviceQueue(context.device, context.queueFamily, 0, &context.queue);
  context.cmdPushDescriptorSet = PFN_vkCmdPushDescriptorSetKHR(
      vkGetDeviceProcAddr(context.device, "vkCmdPushDescriptorSetKHR"));

  VkCommandPoolCreateInfo poolInfo = {VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  poolInfo.queueFamilyIndex = context.queueFamily;
  VK_CHECK(vkCreateCommandPool(context.device, &poolInfo, nullptr, &context.commandPool));
  return true;
}

void destroyContext(Context& context) {
  if (context.device) {
    vkDestroyCommandPool(context.device, context.commandPool, nullptr);
    vkDestroyDevice(context.device, nullptr);
  }
  if (context.messenger) {
    auto destroy = PFN_vkDestroyDebugUtilsMessengerEXT(
        vkGetInstanceProcAddr(context.instance, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(context.instance, context.messenger, nullptr);
  }
  if (context.instance) vkDestroyInstance(context.instance, nullptr);
  context = Context{};
}

VkCommandBuffer beginOneTimeCommands(const Context& context) {
  VkCommandBufferAllocateInfo allocateInfo = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  allocateInfo.commandPool = context.commandPool;
  allocateInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  allocateInfo.commandBufferCount = 1;
  VkCommandBuffer commandBuffer;
  VK_CHECK(vkAllocateCommandBuffers(context.device, &allocateInfo, &commandBuffer));
  VkCommandBufferBeginInfo beginInfo = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  beginInfo.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(commandBuffer, &beginInfo));
  return commandBuffer;
}

void endOneTimeCommands(const Context& context, VkCommandBuffer commandBuffer) {
  VK_CHECK(vkEndCommandBuffer(commandBuffer));
  VkCommandBufferSubmitInfo commandInfo = {VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
  commandInfo.commandBuffer = commandBuffer;
  VkSubmitInfo2 submit = {VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
  submit.commandBufferInfoCount = 1;
  submit.pCommandBufferInfos = &commandInfo;
  VK_CHECK(vkQueueSubmit2(context.queue, 1, &submit, VK_NULL_HANDLE));
  VK_CHECK(vkQueueWaitIdle(context.queue));
  vkFreeCommandBuffers(context.device, context.commandPool, 1, &commandBuffer);
}

} // namespace vk
