// `strands bench --sweep`: the standard, scene-less benchmark. Simulation over strand counts x
// particles per strand, rendering over strand counts x resolutions, each row with median and p95
// GPU ms from timestamps, particles per second, bytes moved per second against a copy-kernel
// bandwidth probe on the same device, and (simulation) the CPU baseline of the same step.
#pragma once
#include "cli.h"

namespace app {

int runSweep(const Options& options);

} // namespace app
