// A small table-driven parser: each flag names the commands that take it, its value's form and
// what it sets. Values are parsed strictly (the whole text, finite numbers, stated ranges).
#include "cli.h"

#include "hair/scene_file.h"
#include "hair/strand_files.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

namespace app {
namespace {

struct Flag {
  const char* name;
  const char* commands; // space-separated list
  const char* valueName; // nullptr for a switch
  const char* help;
  std::function<std::string(Options&, const std::string&)> apply; // returns an error or ""
};

std::string got(const std::string& value) { return " (got '" + value + "')"; }

// Strict unsigned integer in [low, high].
std::string parseCount(const std::string& value, uint64_t low, uint64_t high, uint32_t& out) {
  uint64_t parsed = 0;
  auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), parsed);
  bool ok = !value.empty() && error == std::errc() && end == value.data() + value.size();
  if (!ok || parsed < low || parsed > high) {
    bool digits = !value.empty() && end == value.data() + value.size(); // a number, maybe past 64 bits
    bool tooBig = digits && (error == std::errc::result_out_of_range || (error == std::errc() && parsed > high));
    if (low == 1 && high >= 1000000)
      return (tooBig ? "must be at most " + std::to_string(high) : std::string("must be a positive integer")) +
             got(value);
    return "must be an integer from " + std::to_string(low) + " to " + std::to_string(high) + got(value);
  }
  out = uint32_t(parsed);
  return "";
}

// Strict finite number in [low, high] (or (low, high] when `lowOpen`).
std::string parseNumber(const std::string& value, double low, double high, bool lowOpen, double& out) {
  double parsed = 0;
  auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), parsed);
  bool whole = !value.empty() && end == value.data() + value.size();
  if (whole && error == std::errc::result_out_of_range) return "is out of a 64-bit float's range" + got(value);
  bool ok = whole && error == std::errc() && std::isfinite(parsed);
  if (!ok) return "must be a finite number" + got(value);
  if (parsed < low || parsed > high || (lowOpen && parsed == low)) {
    std::ostringstream range;
    range << "must be " << (lowOpen ? "greater than " : "at least ") << low << " and at most " << high;
    return range.str() + got(value);
  }
  if (lowOpen && low == 0.0)
    if (std::string error = hair::positiveFloatError(parsed, "'" + value + "'"); !error.empty()) return error;
  out = parsed;
  return "";
}

std::string parseVector(const std::string& value, glm::dvec3& out) {
  // Split at every comma, so that an empty last part counts (getline drops it, and took "0,0,0,").
  std::vector<std::string> parts(1);
  for (char c : value)
    if (c == ',')
      parts.emplace_back();
    else
      parts.back() += c;
  if (parts.size() != 3) return "must be three numbers x,y,z" + got(value);
  for (int i = 0; i < 3; ++i) {
    std::string error = parseNumber(parts[i], -1e4, 1e4, false, out[i]);
    if (!error.empty()) return "component " + std::to_string(i + 1) + " " + error;
  }
  return "";
}

// An output path; an empty one names nothing (render had run every frame and then failed, bench had
// quietly written no JSON).
std::string parsePath(const std::string& value, std::string& out) {
  if (value.empty()) return "must be a path" + got(value);
  out = value;
  return "";
}

constexpr uint64_t kMaxParticles = 1ull << 26; // 64 Mi particles: 1 GiB of vec4 per buffer

const std::vector<Flag>& flags() {
  static const std::vector<Flag> table = {
      {"--scene", "view render bench plan", "FILE", "scene JSON (default: the built-in scene, samples/strands/scenes/default.json)",
       [](Options&, const std::string&) { return std::string(); }}, // read first, in parseOptions
      {"--device", "view render bench study", "N", "use Vulkan device N (as listed by the loader)",
       [](Options& o, const std::string& v) {
         uint32_t index = 0;
         std::string error = parseCount(v, 0, 255, index);
         o.context.deviceIndex = int(index);
         return error;
       }},
      {"--validate", "view render bench study", nullptr,
       "enable validation (synchronization too); any message makes the run fail (status 1)",
       [](Options& o, const std::string&) { o.context.validate = true; return std::string(); }},
      {"--frames", "view render bench", "N", "frames to simulate (render: 90; bench: 120 after warm-up; view: until closed)",
       [](Options& o, const std::string& v) { return parseCount(v, 1, 10000000, o.frames); }},
      {"--out", "render study", "PATH", "render: the PNG to write (out/strands.png); study: the folder (out/study)",
       [](Options& o, const std::string& v) { return parsePath(v, o.out); }},
      {"--diagnostics", "view bench", nullptr, "report stretch, penetration and energy, computed on the GPU",
       [](Options& o, const std::string&) { o.diagnostics = true; return std::string(); }},
      {"--cpu-baseline", "bench", nullptr, "also time the same step on the CPU, on one thread and on all",
       [](Options& o, const std::string&) { o.cpuBaseline = true; return std::string(); }},
      {"--cpu-seconds", "bench", "S", "the CPU baseline's budget: no more CPU frames once they took S s (at least 3; 10)",
       [](Options& o, const std::string& v) { return parseNumber(v, 0.0, 1e6, false, o.cpuSeconds); }},
      {"--sweep", "bench", nullptr, "the standard sweep: strand counts x particles (simulation), x resolutions (rendering)",
       [](Options& o, const std::string&) { o.sweep = true; return std::string(); }},
      {"--quick", "study bench", nullptr, "study: 3 knob values, 5 scenes, 30 frames; bench --sweep: 2 sizes each (for CI)",
       [](Options& o, const std::string&) { o.quick = true; return std::string(); }},
      {"--json", "bench", "FILE", "also write the results as JSON",
       [](Options& o, const std::string& v) { return parsePath(v, o.json); }},
      {"--warmup", "bench", "N", "frames run before timing (default 10)",
       [](Options& o, const std::string& v) { return parseCount(v, 0, 100000, o.warmup); }},
      {"--width", "view render bench plan", "W", "image width in pixels (default 1280)",
       [](Options& o, const std::string& v) { return parseCount(v, 16, 16384, o.scene.width); }},
      {"--height", "view render bench plan", "H", "image height in pixels (default 720)",
       [](Options& o, const std::string& v) { return parseCount(v, 16, 16384, o.scene.height); }},
      {"--strands", "view render bench plan", "N", "number of strands (default 6000)",
       [](Options& o, const std::string& v) { return parseCount(v, 1, kMaxParticles, o.scene.strands.count); }},
      {"--particles", "view render bench plan", "N", "particles per strand, root included (default 16)",
       [](Options& o, const std::string& v) { return parseCount(v, 2, 4096, o.scene.strands.particlesPerStrand); }},
      {"--pinned", "view render bench plan", "N", "particles pinned at each strand's root end, root included (default 1)",
       [](Options& o, const std::string& v) { return parseCount(v, 1, 4096, o.scene.strands.pinned); }},
      {"--length", "view render bench plan", "M", "strand length in metres (default 0.24)",
       [](Options& o, const std::string& v) { return parseNumber(v, 0.0, 100.0, true, o.scene.strands.lengthMeters); }},
      {"--dt", "view render bench plan", "S", "frame time step in seconds (default 1/60)",
       [](Options& o, const std::string& v) {
         return parseNumber(v, hair::kMinFrameSeconds, 1.0, false, o.scene.solver.frameSeconds);
       }},
      {"--substeps", "view render bench plan", "N", "substeps per frame (default 4)",
       [](Options& o, const std::string& v) { return parseCount(v, 1, hair::kMaxSubsteps, o.scene.solver.substeps); }},
      {"--damping", "view render bench plan", "S", "DFTL s_damping from 0 (plain FTL) to 1 (default 0.9)",
       [](Options& o, const std::string& v) { return parseNumber(v, 0.0, 1.0, false, o.scene.solver.damping); }},
      {"--gravity", "view render bench plan", "X,Y,Z", "gravity in m/s^2 (default 0,-9.81,0)",
       [](Options& o, const std::string& v) { return parseVector(v, o.scene.solver.gravity); }},
      {"--msaa", "view render bench plan", "N", "MSAA samples: 1, 2, 4 or 8 (default 4; the device's best up to N, or N itself for the compute rasterizer with no head)",
       [](Options& o, const std::string& v) {
         if (v != "1" && v != "2" && v != "4" && v != "8") return "must be 1, 2, 4 or 8" + got(v);
         o.scene.msaa = uint32_t(std::stoul(v));
         return std::string();
       }},
      {"--expansion", "view render bench plan", "MODE",
       "segments to pixels: auto (per device), geometry (geometry shader), vertex (vertex shader) or "
       "compute (compute rasterizer)",
       [](Options& o, const std::string& v) {
         const std::vector<const char*>& names = hair::expansionNames();
         std::string list;
         for (size_t i = 0; i < names.size(); ++i) {
           if (v == names[i]) {
             o.scene.expansion = hair::Expansion(i);
             return std::string();
           }
           list += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
         }
         return "must be " + list + got(v);
       }},
      {"--no-collision", "view render bench plan", nullptr, "strands pass through the head",
       [](Options& o, const std::string&) { o.scene.colliders.clear(); return std::string(); }},
      {"--no-animation", "view render bench plan", nullptr, "the head stays still",
       [](Options& o, const std::string&) { o.scene.motion.kind = hair::AnimationKind::None; return std::string(); }},
  };
  return table;
}

// Why the override `name` would change nothing in `scene` ("" when it would): the emitter's flags
// where the strands come from a file, the solver's where the scene file makes the scene static.
std::string pointlessOverride(const std::string& name, const hair::Scene& scene) {
  bool emitterFlag = name == "--strands" || name == "--particles" || name == "--length";
  if (emitterFlag && scene.strands.source == hair::StrandSource::File)
    return "the scene's strands come from a file (strands.source is \"file\"), so there is nothing to grow";
  bool solverFlag =
      name == "--dt" || name == "--substeps" || name == "--damping" || name == "--gravity" || name == "--pinned";
  if (solverFlag && !scene.solver.simulate)
    return "the scene is static (solver.simulate is false), so there is no simulation to set";
  return "";
}

bool takes(const Flag& flag, const std::string& command) {
  std::stringstream stream(flag.commands);
  for (std::string name; stream >> name;)
    if (name == command) return true;
  return false;
}

const char* summary(const std::string& command) {
  if (command == "view") return "a window with an orbit camera (drag: orbit, scroll: zoom; space: pause, "
                                "s: step, r: reset, a: head animation on/off, esc: quit)";
  if (command == "render") return "simulate offscreen and write the last frame to a PNG";
  if (command == "plan") return "print the frame plan (passes, pipelines and constants, buffers and bytes) as JSON";
  if (command == "study") return "error against run time: solvers x substeps/iterations on reference scenes, with plots";
  return "time the simulation and rendering passes on the GPU (median and p95 per pass)";
}

std::string commandUsage(const std::string& command) {
  std::string text = "usage: strands " + command + " [options]\n  " + summary(command) + "\n\noptions:\n";
  for (const Flag& flag : flags()) {
    if (!takes(flag, command)) continue;
    std::string left = std::string("  ") + flag.name + (flag.valueName ? std::string(" ") + flag.valueName : "");
    left.resize(std::max<size_t>(left.size() + 1, 22), ' ');
    text += left + flag.help + "\n";
  }
  return text + "  --help              this text\n";
}

std::string mainUsage() {
  return "usage: strands <command> [options]\n\ncommands:\n"
         "  view     " + std::string(summary("view")) + "\n"
         "  render   " + summary("render") + "\n"
         "  bench    " + summary("bench") + "\n"
         "  plan     " + summary("plan") + "\n"
         "  study    " + summary("study") + "\n\n"
         "strands <command> --help lists the command's options.\n";
}

} // namespace

Parse parseOptions(int argc, char** argv, Options& options, std::string& message) {
  if (argc < 2) {
    message = mainUsage();
    return Parse::Error;
  }
  std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    message = mainUsage();
    return Parse::Help;
  }
  if (command != "view" && command != "render" && command != "bench" && command != "plan" && command != "study") {
    message = "strands: unknown command '" + command + "' (commands: view, render, bench, plan, study)";
    return Parse::Error;
  }
  options.command = command;
  if (command == "study") options.out = "out/study";
  std::string prefix = "strands " + command + ": ";
  // First every word: a flag the command takes, with its value. Only then the scene file, wherever
  // --scene stands, so the other flags override it; a command without --scene never reads one.
  std::vector<std::pair<const Flag*, std::string>> given;
  auto isGiven = [&](const std::string& name) {
    return std::any_of(given.begin(), given.end(), [&](const auto& flag) { return flag.first->name == name; });
  };
  for (int i = 2; i < argc; ++i) {
    std::string argument = argv[i];
    if (argument == "--help" || argument == "-h") {
      message = commandUsage(command);
      return Parse::Help;
    }
    const Flag* match = nullptr;
    for (const Flag& flag : flags())
      if (argument == flag.name && takes(flag, command)) match = &flag;
    if (!match) {
      message = prefix + "unknown option '" + argument + "' (strands " + command + " --help lists them)";
      return Parse::Error;
    }
    if (isGiven(argument)) { // the last had silently won
      message = prefix + argument + " given twice";
      return Parse::Error;
    }
    std::string value;
    if (match->valueName) {
      if (i + 1 >= argc) {
        message = prefix + match->name + " needs a value (" + match->valueName + ")";
        return Parse::Error;
      }
      value = argv[++i];
    }
    given.push_back({match, value});
  }
  for (const auto& [flag, value] : given)
    if (std::string(flag->name) == "--scene") {
      options.scenePath = value;
      if (!hair::loadScene(options.scenePath, options.scene, message)) {
        message = prefix + message;
        return Parse::Error;
      }
    }
  for (const auto& [flag, value] : given) {
    std::string name = flag->name, error = flag->apply(options, value);
    if (error.empty()) error = pointlessOverride(name, options.scene);
    if (!error.empty()) {
      message = prefix + name + ": " + error;
      return Parse::Error;
    }
  }
  // The sweep is the standard benchmark of the built-in scene: it sets these itself, row by row.
  for (const char* name : {"--scene", "--strands", "--particles", "--width", "--height", "--expansion", "--warmup"})
    if (options.sweep && isGiven(name)) {
      message = prefix + name + ": --sweep sets the scene, the strand and particle counts, the image sizes, the "
                "paths and the warm-up of each row itself (run `strands bench` without --sweep to time one)";
      return Parse::Error;
    }
  // render writes a PNG whatever the name says: a name that promises another format is refused.
  if (command == "render" && hair::lowercaseExtension(options.out) != ".png") {
    message = prefix + "--out: '" + options.out + "' does not end in .png (render writes a PNG)";
    return Parse::Error;
  }
  if (command == "bench" && isGiven("--cpu-seconds") && !options.cpuBaseline && !options.sweep) {
    message = prefix + "--cpu-seconds needs --cpu-baseline or --sweep (it budgets the CPU baseline's frames)";
    return Parse::Error;
  }
  if (command == "bench" && options.quick && !options.sweep) {
    message = prefix + "--quick needs --sweep for bench (it runs the sweep's rows at 2 sizes each; a single bench "
                       "has no rows to cut)";
    return Parse::Error;
  }
  const hair::StrandSettings& strands = options.scene.strands;
  if (strands.source != hair::StrandSource::File && strands.pinned > strands.particlesPerStrand) {
    message = prefix + "--pinned, --particles: " + std::to_string(strands.pinned) +
              " pinned particles is more than the " + std::to_string(strands.particlesPerStrand) +
              " particles of a strand";
    return Parse::Error;
  }
  uint64_t particles = uint64_t(options.scene.strands.count) * options.scene.strands.particlesPerStrand;
  if (particles > kMaxParticles) {
    message = prefix + "--strands x --particles: " + std::to_string(particles) +
              " particles is more than the limit of " + std::to_string(kMaxParticles);
    return Parse::Error;
  }
  if (std::string error = hair::substepGuardError(options.scene.solver); !error.empty()) {
    message = prefix + "--dt, --gravity: " + error + " (solver.max_substep)";
    return Parse::Error;
  }
  return Parse::Run;
}

} // namespace app
