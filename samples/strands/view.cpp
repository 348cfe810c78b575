// `strands view`: the simulation in a GLFW window. Drag to orbit, scroll to zoom; space pauses,
// s steps one frame while paused, r resets, a toggles the head animation, esc quits. The title shows
// the GPU time of each pass (median of the last frames).
#include "app.h"
#include "commands.h"
#include "stats.h"

#include "vk/check.h"
#include "vk/swapchain.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <glm/gtc/constants.hpp>

#include <cmath>
#include <cstdio>

namespace app {
namespace {

// An orbit around the scene camera's target, starting at the scene camera.
struct Orbit {
  glm::dvec3 target;
  double yaw = 0, pitch = 0, distance = 1;
  bool dragging = false;
  double lastX = 0, lastY = 0;
};

struct ViewState {
  Orbit orbit;
  bool paused = false;
  bool stepOnce = false;
  bool animate = true;
  bool reset = false;
};

Orbit orbitFrom(const hair::Camera& camera) {
  Orbit orbit;
  orbit.target = camera.target;
  glm::dvec3 offset = camera.eye - camera.target;
  orbit.distance = glm::length(offset);
  orbit.yaw = std::atan2(offset.x, offset.z);
  orbit.pitch = std::asin(offset.y / orbit.distance);
  return orbit;
}

hair::Camera orbitCamera(const Orbit& orbit, hair::Camera camera) {
  glm::dvec3 direction(std::cos(orbit.pitch) * std::sin(orbit.yaw), std::sin(orbit.pitch),
                       std::cos(orbit.pitch) * std::cos(orbit.yaw));
  camera.target = orbit.target;
  camera.eye = orbit.target + direction * orbit.distance;
  return camera;
}

void onKey(GLFWwindow* window, int key, int, int action, int) {
  if (action != GLFW_PRESS) return;
  ViewState& state = *static_cast<ViewState*>(glfwGetWindowUserPointer(window));
  switch (key) {
  case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window, GLFW_TRUE); break;
  case GLFW_KEY_SPACE: state.paused = !state.paused; break;
  case GLFW_KEY_S: state.stepOnce = true; break;
  case GLFW_KEY_R: state.reset = true; break;
  case GLFW_KEY_A: state.animate = !state.animate; break;
  default: break;
  }
}

void onMouseButton(GLFWwindow* window, int button, int action, int) {
  ViewState& state = *static_cast<ViewState*>(glfwGetWindowUserPointer(window));
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  state.orbit.dragging = action == GLFW_PRESS;
  glfwGetCursorPos(window, &state.orbit.lastX, &state.orbit.lastY);
}

void onCursor(GLFWwindow* window, double x, double y) {
  Orbit& orbit = static_cast<ViewState*>(glfwGetWindowUserPointer(window))->orbit;
  if (!orbit.dragging) return;
  orbit.yaw -= 0.01 * (x - orbit.lastX);
  orbit.pitch = glm::clamp(orbit.pitch + 0.01 * (y - orbit.lastY), -1.5, 1.5);
  orbit.lastX = x;
  orbit.lastY = y;
}

void onScroll(GLFWwindow* window, double, double y) {
  Orbit& orbit = static_cast<ViewState*>(glfwGetWindowUserPointer(window))->orbit;
  orbit.distance = glm::clamp(orbit.distance * std::pow(0.9, y), 0.05, 20.0);
}

void updateTitle(GLFWwindow* window, const App& app, const ViewState& state) {
  size_t count = std::min<size_t>(app.times.size(), 30);
  std::vector<double> simulation, rendering;
  for (size_t i = app.times.size() - count; i < app.times.size(); ++i) {
    if (app.times[i].simulationMs >= 0) simulation.push_back(app.times[i].simulationMs);
    if (app.times[i].renderingMs >= 0) rendering.push_back(app.times[i].renderingMs);
  }
  char diagnostics[160] = "";
  for (size_t i = app.times.size(); i-- > 0;) // the newest frame with stats
    if (const FrameDiagnostics& d = app.times[i].diagnostics; d.valid) {
      std::snprintf(diagnostics, sizeof(diagnostics), " - stretch %.1e, penetration %.2f mm, E %.3g J", d.maxStretch,
                    1e3 * d.maxPenetration, d.energy);
      break;
    }
  std::string parts = renderingPartsText(renderingPartsJson(app, {app.times.end() - count, app.times.end()}));
  char title[384];
  std::snprintf(title, sizeof(title), "strands - simulation %.2f ms, rendering %.2f ms%s (GPU) - %u strands%s%s%s",
                simulation.empty() ? 0.0 : median(simulation), rendering.empty() ? 0.0 : median(rendering),
                parts.empty() ? "" : (" (" + parts + ")").c_str(), app.assets.strands.strandCount(), diagnostics,
                state.paused ? " - paused" : "", state.animate ? "" : " - head still");
  glfwSetWindowTitle(window, title);
}

struct Presenter {
  vk::Swapchain swapchain;
  VkSemaphore acquired[kFramesInFlight] = {};
  std::vector<VkSemaphore> rendered; // one per swapchain image
};

void createPresenter(const App& app, Presenter& presenter, uint32_t width, uint32_t height) {
  VkSwapchainKHR old = presenter.swapchain.swapchain;
  vk::Swapchain next = vk::createSwapchain(app.context, app.surface, width, height, old);
  if (old) vk::destroySwapchain(app.context, presenter.swapchain);
  presenter.swapchain = next;
  VkSemaphoreCreateInfo info = {VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  for (VkSemaphore& semaphore : presenter.acquired)
    if (!semaphore) VK_CHECK(vkCreateSemaphore(app.context.device, &info, nullptr, &semaphore));
  for (VkSemaphore semaphore : presenter.rendered) vkDestroySemaphore(app.context.device, semaphore, nullptr);
  presenter.rendered.assign(presenter.swapchain.images.size(), VK_NULL_HANDLE);
  for (VkSemaphore& semaphore : presenter.rendered)
    VK_CHECK(vkCreateSemaphore(app.context.device, &info, nullptr, &semaphore));
}

void destroyPresenter(const App& app, Presenter& presenter) {
  for (VkSemaphore semaphore : presenter.acquired) vkDestroySemaphore(app.context.device, semaphore, nullptr);
  for (VkSemaphore semaphore : presenter.rendered) vkDestroySemaphore(app.context.device, semaphore, nullptr);
  vk::destroySwapchain(app.context, presenter.swapchain);
}

// Runs one frame into the window. Returns false if the swapchain had to be re-created instead.
bool presentFrame(App& app, Presenter& presenter, ViewState& state, GLFWwindow* window) {
  PerFrame& frame = nextFrame(app);
  VkSemaphore acquired = presenter.acquired[app.frameCount % kFramesInFlight];
  uint32_t imageIndex = 0;
  VkResult result = vkAcquireNextImageKHR(app.context.device, presenter.swapchain.swapchain, UINT64_MAX,
                                          acquired, VK_NULL_HANDLE, &imageIndex);
  VK_CHECK_SWAPCHAIN(result);
  if (result == VK_ERROR_OUT_OF_DATE_KHR) {
    int width, height;
    glfwGetFramebufferSize(window, &width, &height);
    VK_CHECK(vkDeviceWaitIdle(app.context.device));
    createPresenter(app, presenter, uint32_t(width), uint32_t(height));
    return false;
  }
  hair::Camera camera = orbitCamera(state.orbit, app.scene.camera);
  FrameRequest request;
  request.simulate = !state.paused || state.stepOnce;
  request.moveHead = state.animate;
  request.camera = &camera;
  request.presentImage = presenter.swapchain.images[imageIndex];
  request.presentExtent = presenter.swapchain.extent;
  request.waitSemaphore = acquired;
  request.signalSemaphore = presenter.rendered[imageIndex];
  submitFrame(app, frame, request);
  state.stepOnce = false;

  VkPresentInfoKHR present = {VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  present.waitSemaphoreCount = 1;
  present.pWaitSemaphores = &presenter.rendered[imageIndex];
  present.swapchainCount = 1;
  present.pSwapchains = &presenter.swapchain.swapchain;
  present.pImageIndices = &imageIndex;
  VK_CHECK_SWAPCHAIN(vkQueuePresentKHR(app.context.queue, &present));
  return true;
}

} // namespace

int runView(const Options& options) {
  if (!glfwInit()) {
    std::fprintf(stderr, "strands view: cannot open a window (no display? try: xvfb-run -a strands view)\n");
    return kExitFailure;
  }
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE); // the render target keeps the scene's size
  GLFWwindow* window = glfwCreateWindow(int(options.scene.width), int(options.scene.height), "strands", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "strands view: cannot create a %ux%u window\n", options.scene.width, options.scene.height);
    glfwTerminate();
    return kExitFailure;
  }
  App app;
  AppOptions appOptions;
  appOptions.context = options.context;
  appOptions.context.swapchain = true;
  uint32_t extensionCount = 0;
  const char** extensions = glfwGetRequiredInstanceExtensions(&extensionCount);
  appOptions.context.instanceExtensions.assign(extensions, extensions + extensionCount);
  appOptions.scene = options.scene;
  appOptions.diagnostics = options.diagnostics;
  appOptions.createSurface = [window](VkInstance instance) {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    return glfwCreateWindowSurface(instance, window, nullptr, &surface) == VK_SUCCESS ? surface : VK_NULL_HANDLE;
  };
  if (int status = startApp(app, appOptions, "view"); status >= 0) {
    glfwDestroyWindow(window);
    glfwTerminate();
    return status;
  }

  ViewState state;
  state.orbit = orbitFrom(app.scene.camera);
  state.animate = app.scene.motion.kind != hair::AnimationKind::None;
  glfwSetWindowUserPointer(window, &state);
  glfwSetKeyCallback(window, onKey);
  glfwSetMouseButtonCallback(window, onMouseButton);
  glfwSetCursorPosCallback(window, onCursor);
  glfwSetScrollCallback(window, onScroll);

  Presenter presenter;
  int width, height;
  glfwGetFramebufferSize(window, &width, &height);
  createPresenter(app, presenter, uint32_t(width), uint32_t(height));
  uint32_t presented = 0;
  std::string cut; // the loop probes' finding, told once
  while (!glfwWindowShouldClose(window) && (options.frames == 0 || presented < options.frames)) {
    glfwPollEvents();
    if (state.reset) {
      resetApp(app);
      state.reset = false;
    }
    if (!presentFrame(app, presenter, state, window)) continue;
    ++presented;
    if (presented % 15 == 0) updateTitle(window, app, state);
    // The probes only count up, so a read while later frames run may be late, never wrong.
    if (presented % 15 == 0 && cut.empty() && !(cut = loopLimitError(app)).empty())
      std::fprintf(stderr, "strands view: %s\n", cut.c_str());
  }
  finishFrames(app);
  if (cut.empty() && !(cut = loopLimitError(app)).empty()) std::fprintf(stderr, "strands view: %s\n", cut.c_str());
  VK_CHECK(vkDeviceWaitIdle(app.context.device));
  destroyPresenter(app, presenter);
  destroyApp(app);
  glfwDestroyWindow(window);
  glfwTerminate();
  std::printf("presented %u frames\n", presented);
  int status = validationStatus(options, "view");
  return cut.empty() ? status : kExitFailure;
}

} // namespace app
