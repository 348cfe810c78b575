// The sweep: one App per row, timed the way `strands bench` times a scene.
#include "sweep.h"

#include "app.h"
#include "commands.h"
#include "host.h"
#include "plot.h"
#include "stats.h"

#include "hair/scene_file.h"
#include "vk/check.h"
#include "vk/resources.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <map>

namespace app {
namespace {

// Device bandwidth: a 256 MiB buffer-to-buffer copy, timed with timestamps (read plus write).
double probeBandwidthBytesPerSecond(const vk::Context& context) {
  const VkDeviceSize size = 256ull << 20;
  vk::Buffer source = vk::createDeviceBuffer(context, size, 0), target = vk::createDeviceBuffer(context, size, 0);
  vk::TimestampPool pool = vk::createTimestampPool(context, 2);
  std::vector<double> seconds;
  for (int repeat = 0; repeat < 5; ++repeat) {
    VkCommandBuffer cmd = vk::beginOneTimeCommands(context);
    vk::resetTimestamps(cmd, pool);
    vk::writeTimestamp(cmd, pool, 0, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
    VkBufferCopy region = {0, 0, size};
    vkCmdCopyBuffer(cmd, source.buffer, target.buffer, 1, &region);
    vk::writeTimestamp(cmd, pool, 1, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
    vk::endOneTimeCommands(context, cmd);
    std::vector<double> ms = vk::readTimestampsMs(context, pool, 2);
    seconds.push_back((ms[1] - ms[0]) * 1e-3);
  }
  vk::destroyTimestampPool(context, pool);
  vk::destroyBuffer(context, source);
  vk::destroyBuffer(context, target);
  return 2.0 * double(size) / median(seconds);
}

// Bytes one frame moves, counting each access of the shader once at its size: an invocation holds
// its strand through the frame's substeps, so per particle it reads the position and velocity
// (16 B each) and the rest length (4) once and writes the position and velocity (xyz, 12 each) and
// the packed tangent (4) once: 64 B, whatever the substep count. Per strand: its descriptor (48).
double simulationBytesPerFrame(const App& app) {
  double particles = app.assets.strands.particleCount(), strands = app.assets.strands.strandCount();
  return particles * 64.0 + strands * 48.0;
}

std::vector<double> passTimes(const App& app, double FrameTimes::*field, size_t skip) {
  std::vector<double> values;
  for (size_t i = skip; i < app.times.size(); ++i)
    if (app.times[i].*field >= 0.0) values.push_back(app.times[i].*field);
  return values;
}

struct Row {
  nlohmann::json json;
  bool ok = false;
};

Row runRow(const Options& options, hair::Scene scene, bool render, double bandwidth) {
  Row row;
  App app;
  AppOptions appOptions;
  appOptions.context = options.context;
  appOptions.scene = scene;
  std::string error;
  if (createApp(app, appOptions, error) != Created::Ok) { // e.g. more than the device's memory
    std::printf("%u strands x %u particles skipped: %s\n", scene.strands.count, scene.strands.particlesPerStrand,
                error.c_str());
    destroyApp(app);
    return row;
  }
  // Simulation rows interleave the CPU baseline with the GPU frames, one frame each in turn, so that
  // the ratio between them holds on a machine that others share, while the CPU frames fit
  // --cpu-seconds (wantsCpuFrame).
  const uint32_t warmup = 3, frames = options.frames ? options.frames : 24;
  CpuBaseline cpu = cpuBaseline(app);
  for (uint32_t i = 0; i < warmup + frames; ++i) {
    FrameRequest request;
    request.render = render;
    submitFrame(app, nextFrame(app), request);
    if (!render && i >= warmup && wantsCpuFrame(cpu, frames, options.cpuSeconds)) timeCpuFrame(app, cpu);
  }
  finishFrames(app);
  if (std::string cut = loopLimitError(app); !cut.empty()) { // the timings are of cut work
    std::printf("%u strands x %u particles skipped: %s\n", scene.strands.count, scene.strands.particlesPerStrand,
                cut.c_str());
    destroyApp(app);
    return row;
  }
  std::vector<double> ms = passTimes(app, render ? &FrameTimes::renderingMs : &FrameTimes::simulationMs, warmup);
  double seconds = median(ms) * 1e-3;
  uint32_t particles = app.assets.strands.particleCount();
  row.json = {{"strands", app.assets.strands.strandCount()},
              {"particles", particles},
              {"median_ms", median(ms)},
              {"p95_ms", quantile(ms, 0.95)},
              {"frames", ms.size()}};
  if (render) {
    uint64_t pixels = uint64_t(scene.width) * scene.height;
    double targetBytes = double(pixels) * 4.0 * (2.0 * app.plan.samples + 1.0); // colour + depth samples, resolve
    if (app.plan.expansion == hair::Expansion::Compute) // the 64-bit keys, cleared and read once each
      targetBytes += double(pixels) * app.plan.samples * 8.0 * 2.0;
    row.json.update({{"width", scene.width},
                     {"height", scene.height},
                     {"msaa_samples", app.plan.samples},
                     {"expansion", hair::expansionName(app.plan.expansion)},
                     {"parts", renderingPartsJson(app, {app.times.begin() + warmup, app.times.end()})},
                     {"particles_per_second", particles / seconds},
                     {"bytes_per_second", targetBytes / seconds},
                     {"bandwidth_fraction", targetBytes / seconds / bandwidth}});
  } else {
    double bytes = simulationBytesPerFrame(app);
    row.json.update({{"particles_per_strand", scene.strands.particlesPerStrand},
                     {"substeps", app.plan.substeps},
                     {"particles_per_second", double(particles) * app.plan.substeps / seconds},
                     {"bytes_per_frame", bytes},
                     {"bytes_per_second", bytes / seconds},
                     {"bandwidth_fraction", bytes / seconds / bandwidth},
                     {"cpu_1thread_ms", median(cpu.oneThreadMs)},
                     {"cpu_all_threads_ms", median(cpu.allThreadsMs)},
                     {"cpu_threads", cpu.threads},
                     {"cpu_precision", CpuBaseline::kPrecision},
                     {"cpu_first_frame", cpu.firstTimed},
                     {"cpu_frames", cpu.oneThreadMs.size()},
                     {"gpu_speedup_over_1thread", median(cpu.oneThreadMs) / median(ms)}});
  }
  destroyApp(app);
  row.ok = true;
  return row;
}

// What the tables and the plot were measured on: "device (driver)", and the host.
std::string deviceOf(const nlohmann::json& sweep) {
  return deviceLine(sweep["device"].get<std::string>(), sweep["driver"].get<std::string>());
}
std::string hostOf(const nlohmann::json& sweep) {
  return "host: " + hostLine({sweep["host"]["cpu"].get<std::string>(), sweep["host"]["logical_cpus"].get<unsigned>()});
}

std::string markdownOf(const nlohmann::json& sweep) {
  char line[256];
  std::string md = "# strands bench --sweep\n\n" + deviceOf(sweep) + ", " + hostOf(sweep) + "\n\n";
  std::snprintf(line, sizeof(line),
                "Bandwidth probe (256 MiB copy): %.2f GB/s.\n\n## Simulation\n\nCPU: the same DFTL step (the "
                "reference, in float), timing the GPU's frames.\n\n",
                sweep["bandwidth_probe_bytes_per_second"].get<double>() * 1e-9);
  md += line;
  md += "| strands | particles/strand | median ms | p95 ms | particle updates/s | bandwidth | CPU 1 thread ms | "
        "CPU all ms | GPU / CPU 1 thread |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : sweep["simulation"]) {
    std::snprintf(line, sizeof(line), "| %d | %d | %.3f | %.3f | %.3g | %.1f%% | %.3f | %.3f | %.2fx |\n",
                  r["strands"].get<int>(), r["particles_per_strand"].get<int>(), r["median_ms"].get<double>(),
                  r["p95_ms"].get<double>(), r["particles_per_second"].get<double>(),
                  100.0 * r["bandwidth_fraction"].get<double>(), r["cpu_1thread_ms"].get<double>(),
                  r["cpu_all_threads_ms"].get<double>(), r["gpu_speedup_over_1thread"].get<double>());
    md += line;
  }
  md += "\n## Rendering\n\n| strands | width | height | MSAA | expansion | median ms | p95 ms | its passes' medians | "
        "particles/s | bandwidth |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : sweep["rendering"]) {
    std::string parts = renderingPartsText(r["parts"]);
    std::snprintf(line, sizeof(line), "| %d | %d | %d | %d | %s | %.3f | %.3f | %s | %.3g | %.1f%% |\n",
                  r["strands"].get<int>(), r["width"].get<int>(), r["height"].get<int>(), r["msaa_samples"].get<int>(),
                  r["expansion"].get<std::string>().c_str(), r["median_ms"].get<double>(), r["p95_ms"].get<double>(),
                  parts.empty() ? "one render pass" : parts.c_str(), r["particles_per_second"].get<double>(),
                  100.0 * r["bandwidth_fraction"].get<double>());
    md += line;
  }
  return md;
}

// A plot of the sweep's median ms per frame, with what it was measured on and `note` under it.
LogLogPlot millisecondsPlot(const nlohmann::json& sweep, const std::string& title, const std::string& xLabel,
                            const std::string& note) {
  LogLogPlot plot;
  plot.title = title;
  plot.xLabel = xLabel;
  plot.yLabel = "ms per frame (median)";
  plot.caption = {deviceOf(sweep), hostOf(sweep), note};
  return plot;
}

} // namespace

LogLogPlot sweepSimulationPlot(const nlohmann::json& sweep) {
  LogLogPlot plot = millisecondsPlot(sweep, "simulation: GPU ms per frame against particles", "particles",
                                     "DFTL, default scene settings; CPU: the same step in float on one thread");
  std::map<int, PlotSeries> gpu, cpu;
  for (const auto& r : sweep["simulation"]) {
    int perStrand = r["particles_per_strand"].get<int>();
    PlotSeries& g = gpu[perStrand];
    g.name = "GPU, " + std::to_string(perStrand) + " per strand";
    g.x.push_back(r["particles"].get<double>());
    g.y.push_back(r["median_ms"].get<double>());
    PlotSeries& c = cpu[perStrand];
    c.name = "CPU 1 thread, " + std::to_string(perStrand) + " per strand";
    c.x.push_back(r["particles"].get<double>());
    c.y.push_back(r["cpu_1thread_ms"].get<double>());
  }
  for (auto& [perStrand, series] : gpu)
    plot.series.push_back(series);
  for (auto& [perStrand, series] : cpu)
    plot.series.push_back(series);
  return plot;
}

LogLogPlot sweepRenderingPlot(const nlohmann::json& sweep) {
  LogLogPlot plot =
      millisecondsPlot(sweep, "rendering: GPU ms per frame against strands", "strands",
                       "the built-in scene's hair and camera, " +
                           std::to_string(sweep["scene"]["strands"]["particles"].get<int>()) + " particles per strand");
  for (const auto& r : sweep["rendering"]) { // a curve a path, size and sample count, in the rows' order
    std::string name = r["expansion"].get<std::string>() + ", " + std::to_string(r["width"].get<int>()) + "x" +
                       std::to_string(r["height"].get<int>()) + ", " + std::to_string(r["msaa_samples"].get<int>()) +
                       "x MSAA";
    auto curve =
        std::find_if(plot.series.begin(), plot.series.end(), [&](const PlotSeries& s) { return s.name == name; });
    if (curve == plot.series.end()) curve = plot.series.insert(curve, PlotSeries{name, {}, {}});
    curve->x.push_back(r["strands"].get<double>());
    curve->y.push_back(r["median_ms"].get<double>());
  }
  return plot;
}

std::vector<uint32_t> sweepRenderingStrandCounts(bool quick, bool cpuDevice) {
  if (quick) return {1000};
  if (cpuDevice) return {1000, 10000};
  return {1000, 10000, 100000, 1000000};
}

namespace {

// What --json FILE writes: FILE, and beside it STEM.md, STEM_simulation.png and STEM_rendering.png
// (STEM: FILE less .json).
struct SweepOutputs {
  std::string json, markdown, simulationPlot, renderingPlot;
};

SweepOutputs sweepOutputs(const std::string& json) {
  bool suffix = json.size() > 5 && json.substr(json.size() - 5) == ".json";
  std::string stem = suffix ? json.substr(0, json.size() - 5) : json;
  return {json, stem + ".md", stem + "_simulation.png", stem + "_rendering.png"};
}

} // namespace

int runSweep(const Options& options) {
  vk::Context context;
  std::string error;
  if (!vk::createInstance(context, options.context, error) ||
      !vk::createDevice(context, options.context, VK_NULL_HANDLE, error)) {
    std::fprintf(stderr, "strands bench: %s\n", error.c_str());
    vk::destroyContext(context);
    return options.context.deviceIndex >= 0 ? kExitUsage : kExitFailure;
  }
  // Every output, before the rows run.
  SweepOutputs outputs = options.json.empty() ? SweepOutputs{} : sweepOutputs(options.json);
  if (int status =
          refuseUnwritable({outputs.json, outputs.markdown, outputs.simulationPlot, outputs.renderingPlot}, "bench");
      status >= 0) {
    vk::destroyContext(context);
    return status;
  }
  double bandwidth = probeBandwidthBytesPerSecond(context);
  nlohmann::json result = {{"device", context.deviceName},
                           {"driver", context.driverName},
                           {"host", hostJson(thisHost())},
                           {"bandwidth_probe_bytes_per_second", bandwidth},
                           // What every row shares (the built-in scene, with the solver and output
                           // flags given); each row then sets its counts, size and path.
                           {"scene", hair::sceneToJson(options.scene)},
                           {"cpu_seconds", options.cpuSeconds}, // each row's CPU baseline budget
                           {"simulation", nlohmann::json::array()},
                           {"rendering", nlohmann::json::array()}};
  printDeviceAndHost(context);
  std::printf("bandwidth probe (256 MiB copy): %.2f GB/s\n", bandwidth * 1e-9);
  bool cpuDevice = context.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  vk::destroyContext(context);

  std::vector<uint32_t> strandCounts = options.quick
                                           ? std::vector<uint32_t>{1000, 10000}
                                           : std::vector<uint32_t>{1000, 10000, 50000, 100000, 200000, 500000, 1000000};
  std::vector<uint32_t> perStrand = options.quick ? std::vector<uint32_t>{16, 32} : std::vector<uint32_t>{16, 32, 64};
  std::printf("%-10s %-10s %10s %10s %12s %10s %10s %10s\n", "strands", "particles", "median ms", "p95 ms",
              "Mparticle/s", "bandwidth", "cpu 1t ms", "cpu all ms");
  for (uint32_t count : strandCounts)
    for (uint32_t particles : perStrand) {
      hair::Scene scene = options.scene;
      scene.strands.count = count;
      scene.strands.particlesPerStrand = particles;
      scene.width = scene.height = 64;
      Row row = runRow(options, scene, false, bandwidth);
      if (!row.ok) continue;
      const nlohmann::json& r = row.json;
      std::printf("%-10u %-10u %10.3f %10.3f %12.1f %9.1f%% %10.3f %10.3f\n", count, particles,
                  r["median_ms"].get<double>(), r["p95_ms"].get<double>(),
                  r["particles_per_second"].get<double>() * 1e-6, 100.0 * r["bandwidth_fraction"].get<double>(),
                  r["cpu_1thread_ms"].get<double>(), r["cpu_all_threads_ms"].get<double>());
      result["simulation"].push_back(r);
    }
  std::vector<std::pair<uint32_t, uint32_t>> sizes = {{640, 360}, {1280, 720}};
  // All three ways to draw the same quads, so that `--expansion auto` can be a measured choice per
  // device (the compute rasterizer's rows are skipped, with the reason, where it cannot run).
  for (uint32_t count : sweepRenderingStrandCounts(options.quick, cpuDevice))
    for (auto [width, height] : sizes)
      for (hair::Expansion expansion : {hair::Expansion::Geometry, hair::Expansion::Vertex, hair::Expansion::Compute}) {
        hair::Scene scene = options.scene;
        scene.strands.count = count;
        scene.width = width;
        scene.height = height;
        scene.expansion = expansion;
        Row row = runRow(options, scene, true, bandwidth);
        if (!row.ok) continue;
        std::printf("rendering %u strands at %ux%u, %s: %.3f ms median, %.3f p95\n", count, width, height,
                    row.json["expansion"].get<std::string>().c_str(), row.json["median_ms"].get<double>(),
                    row.json["p95_ms"].get<double>());
        result["rendering"].push_back(row.json);
      }
  if (int status = validationStatus(options, "bench"); status != kExitOk) return status;
  if (!options.json.empty()) {
    if (!writeFileAtomic(options.json, result.dump(2) + "\n", error)) {
      std::fprintf(stderr, "strands bench: %s\n", error.c_str());
      return kExitFailure;
    }
    if (!writeFileAtomic(outputs.markdown, markdownOf(result), error) ||
        !writeLogLogPlot(outputs.simulationPlot, sweepSimulationPlot(result), error) ||
        !writeLogLogPlot(outputs.renderingPlot, sweepRenderingPlot(result), error)) {
      std::fprintf(stderr, "strands bench: %s\n", error.c_str());
      return kExitFailure;
    }
    std::printf("wrote %s, %s, %s and %s\n", outputs.json.c_str(), outputs.markdown.c_str(),
                outputs.simulationPlot.c_str(), outputs.renderingPlot.c_str());
  }
  return kExitOk;
}

} // namespace app
