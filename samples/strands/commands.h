// The subcommands. Each returns the process exit status (cli.h).
#pragma once
#include "cli.h"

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
// Prints the validation count and returns kExitFailure if any message was reported under --validate.
int validationStatus(const Options& options, const std::string& command);

} // namespace app
