// `strands bench --sweep`: the standard, scene-less benchmark. Simulation over strand counts x
// particles per strand, rendering over strand counts x resolutions, each row with median and p95
// GPU ms from timestamps, particles per second, bytes moved per second against a copy-kernel
// bandwidth probe on the same device, and (simulation) the CPU baseline of the same step.
#pragma once
#include "cli.h"
#include "plot.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <vector>

namespace app {

int runSweep(const Options& options);

// The sweep's plots, from its JSON: the simulation's GPU ms against particles, a curve for each
// particle count per strand, with the CPU baseline's on one thread; the rendering's GPU ms against
// strands, a curve for each path, size and sample count, in the rows' order.
LogLogPlot sweepSimulationPlot(const nlohmann::json& sweep);
LogLogPlot sweepRenderingPlot(const nlohmann::json& sweep);

// The rendering rows' strand counts: 1k and 10k on a CPU device (lavapipe, where the geometry
// shader takes seconds a frame at 10k strands), up to 1M on any other; 1k alone with --quick.
std::vector<uint32_t> sweepRenderingStrandCounts(bool quick, bool cpuDevice);

} // namespace app
