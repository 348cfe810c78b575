// `strands study`: error against run time. A grid of solvers x accuracy knobs (substeps,
// iterations, s_damping) runs on a set of small scenes with a reference each (the N-link pendulum
// ODE for planar chains, a small-step XPBD chain in double for 3D motion, the rest pose for a
// hanging strand); each run reports GPU ms per frame from timestamps, constraint projections per
// frame (device-independent), and the metrics of docs/NUMERICS.md. Outputs study.csv, study.json,
// study.md and work-precision plots (*.png) into the output folder.
#pragma once
#include "cli.h"

namespace app {

int runStudy(const Options& options);

} // namespace app
