// Command-line parsing for `strands view|render|bench|plan`. Every value a user types is checked; a wrong
// flag or value is one clear message (command, flag, what was wrong, what was given) and status 2.
#pragma once
#include "hair/scene.h"
#include "vk/context.h"

#include <string>

namespace app {

struct Options {
  std::string command; // view, render, bench, plan or study
  std::string scenePath; // empty: the built-in default scene
  vk::ContextOptions context;
  hair::Scene scene = hair::defaultScene();
  uint32_t frames = 0;  // 0: the command's default (render 90, bench 120, view until closed)
  uint32_t warmup = 10; // bench
  std::string out = "out/strands.png"; // render; study: the folder (default out/study)
  bool quick = false;   // study
  bool diagnostics = false; // view and bench: stretch, penetration and energy from the GPU
  bool cpuBaseline = false; // bench: time the same step on the CPU too
  double cpuSeconds = 10.0; // bench: the CPU frames' time budget (a bench run, a sweep row)
  bool sweep = false;       // bench: the standard scene-less sweep
  std::string json;     // bench
};

enum class Parse { Run, Help, Error };

// Parses argv. On Help or Error, `message` holds the text to print (stdout or stderr).
Parse parseOptions(int argc, char** argv, Options& options, std::string& message);

// Exit statuses.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1; // a run-time failure, or validation messages under --validate
constexpr int kExitUsage = 2;   // bad input

} // namespace app
