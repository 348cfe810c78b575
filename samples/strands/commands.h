// The subcommands. Each returns the process exit status (cli.h).
#pragma once
#include "cli.h"

#include <nlohmann/json_fwd.hpp>

namespace app {

int runRender(const Options& options);
int runBench(const Options& options);
int runView(const Options& options);
int runPlan(const Options& options);

// Shared by the commands: creates the app or prints why not; returns an exit status or -1 on success.
struct App;
struct AppOptions;
int startApp(App& app, const AppOptions& options, const std::string& command);
// Prints why the first of `paths` that cannot be written cannot (empty paths are skipped: outputs
// not asked for) and returns kExitUsage; -1 when all can.
int refuseUnwritable(const std::vector<std::string>& paths, const std::string& command);
// The rendering's parts over the rendered frames of `times` (hair::renderingParts, in order), as
// rows of `name`, `median_ms` and `p95_ms`; empty where the frame is not parted.
struct FrameTimes;
nlohmann::json renderingPartsJson(const App& app, const std::vector<FrameTimes>& times);
// "raster 61.2, head 7.1, resolve 27.9 ms": the parts' medians, or "" where there are none.
std::string renderingPartsText(const nlohmann::json& parts);
// Prints the validation count and returns kExitFailure if any message was reported under --validate.
int validationStatus(const Options& options, const std::string& command);

} // namespace app
