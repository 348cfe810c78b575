// `strands render` and `strands bench`: offscreen, fixed time step, timings from GPU timestamps.
#include "commands.h"

#include "app.h"
#include "host.h"
#include "stats.h"

#include "hair/scene_file.h"

#include "vk/image_file.h"

#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>

namespace app {

int startApp(App& app, const AppOptions& options, const std::string& command) {
  std::string error;
  Created created = createApp(app, options, error);
  if (created == Created::Ok) {
    printDeviceAndHost(app.context);
    return -1;
  }
  std::fprintf(stderr, "strands %s: %s\n", command.c_str(), error.c_str());
  destroyApp(app);
  return created == Created::BadInput ? kExitUsage : kExitFailure;
}

int refuseUnwritable(const std::vector<std::string>& paths, const std::string& command) {
  for (const std::string& path : paths)
    if (std::string error = path.empty() ? "" : whyUnwritable(path); !error.empty()) {
      std::fprintf(stderr, "strands %s: %s\n", command.c_str(), error.c_str());
      return kExitUsage;
    }
  return -1;
}

int validationStatus(const Options& options, const std::string& command) {
  if (!options.context.validate) return kExitOk;
  uint32_t count = vk::validationMessageCount();
  if (count == 0) {
    std::printf("validation: no messages\n");
    return kExitOk;
  }
  std::fprintf(stderr, "strands %s: %u validation message%s (see above)\n", command.c_str(), count,
               count == 1 ? "" : "s");
  return kExitFailure;
}

namespace {

std::vector<double> column(const std::vector<FrameTimes>& times, double FrameTimes::*field) {
  std::vector<double> values;
  for (const FrameTimes& time : times)
    if (time.*field >= 0.0) values.push_back(time.*field);
  return values;
}

} // namespace

nlohmann::json renderingPartsJson(const App& app, const std::vector<FrameTimes>& times) {
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> names = hair::renderingParts(app.renderer);
  for (size_t i = 0; i < names.size(); ++i) {
    std::vector<double> ms;
    for (const FrameTimes& time : times)
      if (i < time.renderingPartsMs.size()) ms.push_back(time.renderingPartsMs[i]);
    if (!ms.empty()) rows.push_back({{"name", names[i]}, {"median_ms", median(ms)}, {"p95_ms", quantile(ms, 0.95)}});
  }
  return rows;
}

std::string renderingPartsText(const nlohmann::json& parts) {
  std::string text;
  for (const auto& part : parts) {
    char item[64];
    std::snprintf(item, sizeof(item), "%s%s %.1f", text.empty() ? "" : ", ", part["name"].get<std::string>().c_str(),
                  part["median_ms"].get<double>());
    text += item;
  }
  return text.empty() ? text : text + " ms";
}

namespace {

// The dispatches a frame's substeps take: one, unless the device's loop limit splits the frame.
uint32_t dispatchesPerFrame(const App& app) {
  uint32_t perDispatch = std::max(app.simulation.substepsPerDispatch, 1u);
  return (hair::effectiveSubsteps(app.scene.solver) + perDispatch - 1) / perDispatch;
}

// The substeps a frame takes, with the guard's share; a static scene has none to print (it had
// printed the solver's, which it never runs).
std::string steppingText(const App& app) {
  if (!app.plan.simulate) return "static (no simulation pass)";
  const hair::Solver& solver = app.scene.solver;
  uint32_t substeps = hair::effectiveSubsteps(solver);
  char text[64];
  std::snprintf(text, sizeof(text), "%u substeps of %.4g ms", substeps, 1e3 * solver.frameSeconds / substeps);
  std::string stepping = text;
  if (substeps != solver.substeps)
    stepping += " (raised from " + std::to_string(solver.substeps) + " by solver.max_substep)";
  // On a device that caps an invocation's loop passes, a frame may take several dispatches.
  if (dispatchesPerFrame(app) > 1)
    stepping += " in " + std::to_string(dispatchesPerFrame(app)) + " dispatches of up to " +
                std::to_string(app.simulation.substepsPerDispatch) + " (the device's loop limit)";
  return stepping;
}

void printSceneLine(const App& app) {
  const hair::Scene& scene = app.scene;
  // The device's highest sample count up to the one asked for: say so when it is fewer.
  unsigned samples = unsigned(app.renderer.target.samples);
  std::string lowered;
  if (samples != scene.msaa) {
    std::vector<std::string> offered;
    for (unsigned count = 1; count <= 64; count *= 2)
      if (app.context.colorDepthSampleCounts & count) offered.push_back(std::to_string(count));
    lowered = " (" + std::to_string(scene.msaa) + " asked; " + app.context.deviceName + " offers ";
    for (size_t i = 0; i < offered.size(); ++i)
      lowered += (i == 0 ? "" : i + 1 == offered.size() ? " and " : ", ") + offered[i];
    lowered += ")";
  }
  bool pinsPastRoot = app.plan.simulate && app.plan.maxPinnedPerStrand > 1;
  std::string pins =
      pinsPastRoot ? ", up to " + std::to_string(app.plan.maxPinnedPerStrand) + " particles pinned a strand" : "";
  std::printf("scene: %u strands, %u particles%s, %s, %ux%u, %ux MSAA%s\n", app.assets.strands.strandCount(),
              app.assets.strands.particleCount(), pins.c_str(), steppingText(app).c_str(), scene.width, scene.height,
              samples, lowered.c_str());
  // Follow-the-leader has no bending stiffness: where the pins hold a strand's first segments, its
  // free part hangs from them at a sharp bend (README, known limits).
  hair::SolverMethod method = scene.solver.method;
  if (pinsPastRoot && (method == hair::SolverMethod::Dftl || method == hair::SolverMethod::Ftl))
    std::printf("note: the %s solver has no bending stiffness, so a strand bends sharply where its free part hangs "
                "from its pinned part (README, known limits); solver.method \"xpbd\" with solver.bending true keeps "
                "the bend smooth\n",
                hair::solverName(method));
}

// The CPU baseline: the same step (the reference, the very algorithm of the shader, in float as the
// GPU steps) on one thread and on all, from the host milliseconds of frames timed in turn with the
// GPU's, within the budget of `seconds` (wantsCpuFrame).
nlohmann::json cpuBaselineJson(const CpuBaseline& cpu, double gpuMedianMs, double seconds) {
  uint32_t all = cpu.threads;
  nlohmann::json result = {{"precision", CpuBaseline::kPrecision},
                           {"frames", cpu.oneThreadMs.size()},
                           {"first_frame", cpu.firstTimed},
                           {"threads", all},
                           {"budget_seconds", seconds}};
  result["one_thread_ms"] = median(cpu.oneThreadMs);
  result["all_threads_ms"] = median(cpu.allThreadsMs);
  std::printf("cpu baseline (%s, same step): %.3f ms on 1 thread, %.3f ms on %u; the GPU simulation is %.2fx the "
              "single thread\n",
              CpuBaseline::kPrecision, result["one_thread_ms"].get<double>(), result["all_threads_ms"].get<double>(), all,
              result["one_thread_ms"].get<double>() / gpuMedianMs);
  result["gpu_speedup_over_one_thread"] = result["one_thread_ms"].get<double>() / gpuMedianMs;
  return result;
}

// Over every frame's diagnostics: the worst stretch, penetration and speed, the resets, and the
// realized energy of the last frame over that of the first.
nlohmann::json diagnosticsJson(const std::vector<FrameTimes>& times) {
  FrameDiagnostics worst;
  double first = NAN, last = NAN;
  for (const FrameTimes& time : times) {
    const FrameDiagnostics& d = time.diagnostics;
    if (!d.valid) continue;
    worst.maxStretch = std::max(worst.maxStretch, d.maxStretch);
    worst.maxPenetration = std::max(worst.maxPenetration, d.maxPenetration);
    worst.penetrating = std::max(worst.penetrating, d.penetrating);
    worst.maxSpeed = std::max(worst.maxSpeed, d.maxSpeed);
    worst.nonFiniteResets += d.nonFiniteResets;
    worst.teleportResets += d.teleportResets;
    if (std::isnan(first)) first = d.energy;
    last = d.energy;
  }
  if (std::isnan(first)) { // no frame was simulated
    std::printf("diagnostics: none, the scene is static (no gravity and no head motion, or solver.simulate false)\n");
    return nullptr;
  }
  // The energy is measured from its floor (every strand hanging straight down at rest), so it is
  // never negative; a first frame with none (no gravity, at rest) has no ratio.
  bool ratio = first > 0.0 && std::isfinite(first) && std::isfinite(last);
  char energy[64] = "E/E0 - (no energy at the first frame)";
  if (ratio) std::snprintf(energy, sizeof(energy), "E/E0 %.4f", last / first);
  std::printf("diagnostics: max stretch %.3g, max penetration %.3g mm (%llu particles), %s, max speed %.3g m/s, "
              "resets %llu NaN + %llu teleport\n",
              worst.maxStretch, 1e3 * worst.maxPenetration, (unsigned long long)worst.penetrating, energy,
              worst.maxSpeed, (unsigned long long)worst.nonFiniteResets, (unsigned long long)worst.teleportResets);
  return {{"max_stretch", worst.maxStretch},
          {"max_penetration_m", worst.maxPenetration},
          {"max_penetrating_particles", worst.penetrating},
          {"energy_ratio", ratio ? nlohmann::json(last / first) : nlohmann::json(nullptr)},
          {"max_speed_m_s", worst.maxSpeed},
          {"nan_resets", worst.nonFiniteResets},
          {"teleport_resets", worst.teleportResets}};
}

} // namespace

int runRender(const Options& options) {
  App app;
  AppOptions appOptions;
  appOptions.context = options.context;
  appOptions.scene = options.scene;
  if (int status = startApp(app, appOptions, "render"); status >= 0) return status;
  if (options.out == Options{}.out) mkdir("out", 0777); // the default's folder, as `make run` makes it
  if (int status = refuseUnwritable({options.out}, "render"); status >= 0) { // before the frames run
    destroyApp(app);
    return status;
  }
  printSceneLine(app);
  uint32_t frames = options.frames ? options.frames : 90;
  vk::Rgba8Image image = renderOffscreen(app, frames);
  std::vector<double> simulation = column(app.times, &FrameTimes::simulationMs);
  std::vector<double> rendering = column(app.times, &FrameTimes::renderingMs);
  if (simulation.empty())
    std::printf("simulation: none (a static scene: the plan has no simulation pass)\n");
  else
    std::printf("simulation: %.3f ms median per frame, p95 %.3f ms, over %u frames (GPU timestamps)\n",
                median(simulation), quantile(simulation, 0.95), frames);
  std::string parts = renderingPartsText(renderingPartsJson(app, {app.times.back()}));
  std::printf("rendering: %.3f ms for the last frame (%sGPU timestamps)\n", rendering.back(),
              parts.empty() ? "" : (parts + "; ").c_str());
  std::string cut = loopLimitError(app);
  destroyApp(app);
  if (!cut.empty()) {
    std::fprintf(stderr, "strands render: %s; no image was written\n", cut.c_str());
    return kExitFailure;
  }
  if (int status = validationStatus(options, "render"); status != kExitOk) return status;
  std::string error;
  if (!vk::writePng(options.out, image, error)) {
    std::fprintf(stderr, "strands render: %s\n", error.c_str());
    return kExitFailure;
  }
  std::printf("wrote %s\n", options.out.c_str());
  return kExitOk;
}

int runPlan(const Options& options) {
  hair::SceneAssets assets;
  std::string error;
  if (!hair::loadSceneAssets(options.scene, assets, error)) {
    std::fprintf(stderr, "strands plan: %s\n", error.c_str());
    return kExitUsage;
  }
  const uint32_t samples = options.scene.msaa; // what the renderer asks for; the device may offer fewer
  nlohmann::json plan = hair::planToJson(hair::makePlan(options.scene, assets.strands, assets.headMesh, samples));
  plan["scene"] = options.scenePath.empty() ? "built-in default" : options.scenePath;
  plan["msaa_samples"] = samples;
  if (options.scene.expansion == hair::Expansion::Auto)
    plan["expansion"] = "auto: the device decides (compute on lavapipe, geometry on GPUs); planned here as geometry";
  if (options.scene.expansion == hair::Expansion::Compute)
    plan["deferred_walks"] = "planned for a device without a loop-pass cap; on lavapipe the frame adds the "
                             "strands_raster_chunks dispatch and the raster_chunks list (4 B a segment)";
  std::printf("%s\n", plan.dump(2).c_str());
  return kExitOk;
}

int runBench(const Options& options) {
  App app;
  AppOptions appOptions;
  appOptions.context = options.context;
  appOptions.scene = options.scene;
  appOptions.diagnostics = options.diagnostics;
  if (int status = startApp(app, appOptions, "bench"); status >= 0) return status;
  if (int status = refuseUnwritable({options.json}, "bench"); status >= 0) { // before the frames run
    destroyApp(app);
    return status;
  }
  printSceneLine(app);
  uint32_t frames = options.frames ? options.frames : 120;
  // With --cpu-baseline, the first (up to) 10 measured frames alternate with a CPU frame on one
  // thread and one on all, so that load from elsewhere on the machine hits both alike, while the
  // CPU frames fit --cpu-seconds (wantsCpuFrame).
  CpuBaseline cpu = cpuBaseline(app);
  for (uint32_t i = 0; i < options.warmup + frames; ++i) {
    submitFrame(app, nextFrame(app), FrameRequest{});
    if (options.cpuBaseline && app.plan.simulate && i >= options.warmup && wantsCpuFrame(cpu, 10, options.cpuSeconds))
      timeCpuFrame(app, cpu);
  }
  finishFrames(app);
  if (std::string cut = loopLimitError(app); !cut.empty()) {
    std::fprintf(stderr, "strands bench: %s; nothing was written\n", cut.c_str());
    destroyApp(app);
    return kExitFailure;
  }
  std::vector<FrameTimes> measured(app.times.begin() + options.warmup, app.times.end());
  nlohmann::json result;
  result["device"] = app.context.deviceName;
  result["driver"] = app.context.driverName;
  result["host"] = hostJson(thisHost());
  result["strands"] = app.assets.strands.strandCount();
  result["particles"] = app.assets.strands.particleCount();
  result["substeps"] = hair::effectiveSubsteps(app.scene.solver); // what each frame takes, the guard's included
  result["frame_seconds"] = app.scene.solver.frameSeconds;
  if (app.plan.simulate) { // how the device takes a frame: dispatches, and DFTL's pipelined stages (0: PBD)
    result["substeps_per_dispatch"] = std::max(app.simulation.substepsPerDispatch, 1u);
    result["dispatches_per_frame"] = dispatchesPerFrame(app);
    result["dftl_stages"] = app.simulation.stages;
  }
  result["width"] = app.scene.width;
  result["height"] = app.scene.height;
  result["msaa_samples"] = unsigned(app.renderer.target.samples);
  result["expansion"] = hair::expansionName(app.plan.expansion);
  result["scene"] = hair::sceneToJson(app.scene); // every setting, the expansion as resolved
  result["warmup_frames"] = options.warmup;
  result["frames"] = frames;
  std::printf("%-12s %10s %10s\n", "pass", "median ms", "p95 ms");
  for (auto [name, field] :
       {std::pair{"simulation", &FrameTimes::simulationMs}, std::pair{"rendering", &FrameTimes::renderingMs}}) {
    std::vector<double> values = column(measured, field);
    if (values.empty()) continue; // the plan has no such pass
    result["passes"][name] = {
        {"median_ms", median(values)}, {"p95_ms", quantile(values, 0.95)}, {"frames", values.size()}};
    std::printf("%-12s %10.3f %10.3f\n", name, median(values), quantile(values, 0.95));
  }
  if (result["passes"].contains("rendering")) { // each part's own median and p95, not summing to the whole's
    nlohmann::json parts = renderingPartsJson(app, measured);
    for (const auto& part : parts)
      std::printf("  %-10s %10.3f %10.3f\n", part["name"].get<std::string>().c_str(), part["median_ms"].get<double>(),
                  part["p95_ms"].get<double>());
    result["passes"]["rendering"]["parts"] = parts;
  }
  nlohmann::json plan = hair::planToJson(app.plan);
  result["memory"] = {{"total_bytes", plan["total_bytes"]},
                      {"bytes_per_particle", plan["bytes_per_particle"]},
                      {"bytes_per_strand_besides_particles", plan["bytes_per_strand_besides_particles"]},
                      {"bytes_for_the_image", plan["bytes_for_the_image"]}};
  if (options.diagnostics) result["diagnostics"] = diagnosticsJson(app.times);
  if (options.cpuBaseline && app.plan.simulate)
    result["cpu_baseline"] = cpuBaselineJson(cpu, result["passes"]["simulation"]["median_ms"], options.cpuSeconds);
  destroyApp(app);
  if (int status = validationStatus(options, "bench"); status != kExitOk) return status;
  if (!options.json.empty()) {
    std::string error;
    if (!writeFileAtomic(options.json, result.dump(2) + "\n", error)) {
      std::fprintf(stderr, "strands bench: %s\n", error.c_str());
      return kExitFailure;
    }
    std::printf("wrote %s\n", options.json.c_str());
  }
  return kExitOk;
}

} // namespace app
