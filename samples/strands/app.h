// The application that wires the Vulkan layer to the hair layer: one device, one strand set, its
// simulation and renderer, and the frame loop. Each frame is two submissions (simulation, then
// rendering) with their own timestamps, since lavapipe misreads a timestamp in a command buffer
// that also renders (hair::recordRender says which timestamps it reads right). Two frames are in
// flight; each frame's timings are read after its fence.
#pragma once
#include "hair/assets.h"
#include "hair/plan.h"
#include "hair/reference.h"
#include "hair/renderer.h"
#include "hair/scene.h"
#include "hair/simulation.h"
#include "hair/strands.h"
#include "vk/context.h"
#include "vk/image_file.h"
#include "vk/timestamps.h"

#include <functional>
#include <string>
#include <vector>

namespace app {

constexpr uint32_t kFramesInFlight = 2;

struct PerFrame {
  VkCommandBuffer simulate = VK_NULL_HANDLE;
  VkCommandBuffer render = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  vk::TimestampPool timestamps; // 0-1 simulation, 2-3 rendering, 4 on: after its parts but the last
  vk::Buffer statsReadback;     // host copy of the per-strand stats (diagnostics on)
  bool pending = false;         // submitted, timings not read yet
  bool simulated = false;
  bool rendered = false;
};

// Run-time diagnostics of one frame's last substep, computed on the GPU (StrandStats) and read a
// frame later. Energy uses the realized velocity, and its potential is measured from the lowest
// point each particle can reach, so E >= 0 and E(t)/E(0) < 1 means energy lost.
struct FrameDiagnostics {
  bool valid = false;
  double maxStretch = 0.0;     // max |l/l0 - 1|
  double maxPenetration = 0.0; // metres
  uint64_t penetrating = 0;    // particles inside a collider
  double energy = 0.0;         // J, unit masses
  double maxSpeed = 0.0;       // m/s, realized
  uint64_t nonFiniteResets = 0, teleportResets = 0;
};

struct FrameTimes {
  double simulationMs = 0.0; // negative when the frame did not simulate
  double renderingMs = 0.0;  // negative when the frame did not render
  std::vector<double> renderingPartsMs; // of a rendered frame, one for each of hair::renderingParts
  FrameDiagnostics diagnostics;
};

struct App {
  vk::Context context;
  VkSurfaceKHR surface = VK_NULL_HANDLE; // view only
  hair::Scene scene;
  hair::SceneAssets assets;
  hair::FramePlan plan;
  hair::Simulation simulation;
  hair::StrandRenderer renderer;
  PerFrame frames[kFramesInFlight];
  uint64_t frameCount = 0; // frames submitted
  uint64_t simulatedFrames = 0;
  uint64_t headFrames = 0;       // frames the head animation has advanced
  std::vector<FrameTimes> times; // one per finished frame, in order
  double energyFloor = 0.0;      // sum of m |g| s over free particles (s: arc length from the root)
};

struct AppOptions {
  vk::ContextOptions context;
  hair::Scene scene;
  bool diagnostics = false; // per-strand stats on the GPU, read back a frame later
  // Creates the window surface once the instance exists (view only).
  std::function<VkSurfaceKHR(VkInstance)> createSurface;
};

// Whether the plan's buffers, images and dispatches fit the device, so that an oversized scene is a
// clear error rather than a failed allocation or an invalid dispatch.
bool fitsDevice(const vk::Context& context, const hair::FramePlan& plan, std::string& error);

enum class Created { Ok, BadInput, Failed };
// BadInput: the scene's assets or the --device choice were wrong (exit status 2).
Created createApp(App& app, const AppOptions& options, std::string& error);
void destroyApp(App& app);

// What one frame does. `present` images are given by the view: the rendered image is blitted there.
struct FrameRequest {
  bool simulate = true;
  bool moveHead = true;
  bool render = true;
  const hair::Camera* camera = nullptr; // default: the scene's camera
  VkImage presentImage = VK_NULL_HANDLE;
  VkExtent2D presentExtent = {};
  VkSemaphore waitSemaphore = VK_NULL_HANDLE;   // the swapchain image is acquired
  VkSemaphore signalSemaphore = VK_NULL_HANDLE; // the blit is done, present may go
};

// Waits for the frame slot to be free (collecting its timings) and returns it.
PerFrame& nextFrame(App& app);
void submitFrame(App& app, PerFrame& frame, const FrameRequest& request);
// Waits for every frame in flight and collects its timings.
void finishFrames(App& app);
// Why the frames run so far are wrong, or "" when they are not: on a device that ends a shader
// invocation's loops after a number of passes (lavapipe), the loop probes of the simulation and of
// the compute rasterizer count the invocations that reached that limit, which the work's split
// (counted from the shaders' loops) is meant to prevent. Complete after finishFrames.
std::string loopLimitError(const App& app);
// The same from the probes' counts (invocations of the simulation and of the compute rasterizer).
std::string loopLimitError(const vk::Context& context, uint32_t simulation, uint32_t rendering);
// Restores the initial strand state and the head's rest pose.
void resetApp(App& app);

// Simulates `frames` frames offscreen and returns the last one's image (`strands render` and the
// reference-image test). The last two frames render: the first warms the pipelines (lavapipe
// compiles at first use), the second is the image and its timing.
vk::Rgba8Image renderOffscreen(App& app, uint32_t frames);

// The CPU baseline: the same step (the reference, the shader's own algorithm, in float as on the
// GPU) timed on the host, from rest, a frame at a time, so that a benchmark can interleave it with
// the GPU's frames (on a shared, noisy machine both then see the same disturbances).
// One run on one thread and one on all, each with its own state and frame times.
struct CpuBaseline {
  uint32_t threads = 1; // "all": the hardware's
  using Real = float;
  static constexpr const char* kPrecision = "float"; // Real's name, for the reports
  hair::BasicReferenceState<Real> oneThread, allThreads;
  uint64_t frame = 0;      // the next frame the states step
  uint64_t firstTimed = 0; // the first frame timed
  std::vector<double> oneThreadMs, allThreadsMs;
};
CpuBaseline cpuBaseline(const App& app);
// Waits for the GPU frames in flight (so the two do not overlap), steps the CPU's states untimed up
// to the frame the GPU stepped last, then times that frame on one thread and on all: a frame's cost
// on the CPU depends on the hair's pose (contacts cost more), so both time the same frames.
void timeCpuFrame(App& app, CpuBaseline& baseline);
// Whether to time another CPU frame: up to `most`, and after the first 3 only while the frames
// timed (one thread and all together) have taken less than `seconds`: at a million strands a CPU
// frame on one thread takes seconds, and a row of the sweep times 24.
bool wantsCpuFrame(const CpuBaseline& baseline, size_t most, double seconds);

// The camera view of the scene at the app's current time.
hair::View sceneView(const App& app, const hair::Camera& camera);

} // namespace app
