// strands: GPU hair. `strands view | render | bench | plan [options]`; `strands --help` lists them.
#include "cli.h"
#include "commands.h"
#include "study.h"
#include "sweep.h"

#include <cstdio>

int main(int argc, char** argv) {
  app::Options options;
  std::string message;
  switch (app::parseOptions(argc, argv, options, message)) {
  case app::Parse::Help: std::printf("%s", message.c_str()); return app::kExitOk;
  case app::Parse::Error: std::fprintf(stderr, "%s\n", message.c_str()); return app::kExitUsage;
  case app::Parse::Run: break;
  }
  if (options.command == "render") return app::runRender(options);
  if (options.command == "bench") return options.sweep ? app::runSweep(options) : app::runBench(options);
  if (options.command == "plan") return app::runPlan(options);
  if (options.command == "study") return app::runStudy(options);
  return app::runView(options);
}
