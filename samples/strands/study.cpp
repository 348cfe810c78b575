// The study: cases, configurations, one GPU run per pair, and the reports.
#include "study.h"

#include "app.h"
#include "commands.h"
#include "host.h"
#include "plot.h"
#include "stats.h"

#include "hair/metrics.h"
#include "hair/pendulum_ode.h"
#include "hair/plan.h"
#include "hair/simulation.h"
#include "hair/xpbd_reference.h"
#include "vk/check.h"
#include "vk/timestamps.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <sys/stat.h>

namespace app {
namespace {

constexpr uint32_t kCopies = 512;      // identical strands per run, so the GPU time means something
constexpr double kTolerance = 1e-2;    // E_pos of 1% of the strand length

enum class ReferenceKind { Ode, Xpbd, Rest, None };

struct StudyCase {
  std::string name;
  hair::Scene scene;
  std::vector<glm::dvec3> strand; // head-space points, root first
  ReferenceKind reference;
  hair::PlanarChain chain;        // Ode
  std::vector<double> theta0;     // Ode
  uint32_t frames;
};

struct StudyConfig {
  std::string family;
  hair::SolverMethod method;
  double damping;
  uint32_t substeps;
  uint32_t iterations;
};

struct StudyResult {
  const StudyCase* scene;
  StudyConfig config;
  double gpuMedianMs = 0, gpuP95Ms = 0, projections = 0;
  double positionError = NAN, tipError = NAN, maxStretch = 0, rmsStretch = 0, energyRatio = NAN;
  double penetration = 0;
  double periodError = NAN; // pendulum: measured period / exact - 1
  uint64_t penetrating = 0, nonFinite = 0;
  double maxSpeed = 0;
  uint32_t loopCuts = 0; // invocations the device cut short (the loop probe, lavapipe)
};

hair::Scene baseScene() {
  hair::Scene scene;
  scene.head.shape = hair::HeadShape::None;
  scene.colliders.clear();
  scene.motion.kind = hair::AnimationKind::None;
  scene.solver.maxSubstepSeconds = 1.0; // the study sets substeps itself
  scene.solver.guards = false;          // measure the solvers, not the guards
  return scene;
}

StudyCase planarCase(const std::string& name, uint32_t links, double length, double angle, uint32_t frames) {
  StudyCase c{name, baseScene(), {}, ReferenceKind::Ode, {}, {}, frames};
  c.chain.lengths.assign(links, length / links);
  c.chain.masses.assign(links, 1.0);
  c.theta0.assign(links, angle);
  c.strand = hair::chainPositions(c.chain, c.theta0);
  return c;
}

StudyCase straightCase(const std::string& name, uint32_t particles, double length, glm::dvec3 direction,
                       ReferenceKind reference, uint32_t frames) {
  StudyCase c{name, baseScene(), {}, reference, {}, {}, frames};
  for (uint32_t i = 0; i < particles; ++i) c.strand.push_back(glm::normalize(direction) * (length * i / (particles - 1)));
  return c;
}

std::vector<StudyCase> studyCases(bool quick) {
  uint32_t frames = quick ? 30 : 60;
  std::vector<StudyCase> cases;
  cases.push_back(planarCase("pendulum", 1, 0.2, glm::radians(30.0), 150)); // 2.5 s: the period needs two swings
  cases.push_back(planarCase("chain_drop", 10, 0.25, glm::radians(90.0), frames));
  cases.push_back(straightCase("hanging_rest", 16, 0.25, {0, -1, 0}, ReferenceKind::Rest, frames));
  StudyCase driven = straightCase("driven_root", 16, 0.25, {0, -1, 0}, ReferenceKind::Xpbd, frames);
  driven.scene.motion.kind = hair::AnimationKind::Swing; // 30 degrees of yaw and 4 cm of sway at 0.6 Hz
  driven.scene.motion.frequencyHz = 1.5;
  driven.strand = {};
  for (uint32_t i = 0; i < 16; ++i) driven.strand.push_back({0.05, -0.25 * i / 15.0, 0.0}); // off the yaw axis
  cases.push_back(driven);
  StudyCase fast = straightCase("fast_collision", 16, 1.0, {1, 0, 0}, ReferenceKind::None, frames);
  fast.scene.solver.gravity = {0, -98.1, 0}; // 10 g: the tip passes the sphere at about 14 m/s
  fast.scene.colliders = {{{0.7, -0.7, 0.0}, 0.05}};
  cases.push_back(fast);
  if (!quick) cases.push_back(straightCase("scale_128", 128, 0.5, {1, 0, 0}, ReferenceKind::Xpbd, frames));
  return cases;
}

std::vector<StudyConfig> studyConfigs(bool quick) {
  std::vector<uint32_t> substeps = quick ? std::vector<uint32_t>{1, 4, 16} : std::vector<uint32_t>{1, 2, 4, 8, 16, 32, 64, 128};
  std::vector<StudyConfig> configs;
  for (uint32_t n : substeps) {
    configs.push_back({"dftl s=0.9", hair::SolverMethod::Dftl, 0.9, n, 1});
    configs.push_back({"dftl s=1", hair::SolverMethod::Dftl, 1.0, n, 1});
    configs.push_back({"ftl", hair::SolverMethod::Ftl, 0.0, n, 1});
    configs.push_back({"pbd gauss-seidel", hair::SolverMethod::PbdGaussSeidel, 0.0, n, 1});
    configs.push_back({"pbd jacobi", hair::SolverMethod::PbdJacobi, 0.0, n, 1});
    configs.push_back({"xpbd", hair::SolverMethod::Xpbd, 0.0, n, 1});
  }
  for (uint32_t k : quick ? std::vector<uint32_t>{1, 4, 16} : std::vector<uint32_t>{1, 2, 4, 8, 16, 32})
    configs.push_back({"pbd gauss-seidel, iterations", hair::SolverMethod::PbdGaussSeidel, 0.0, 1, k});
  return configs;
}

// Reference positions of the strand at the end of each frame (empty for ReferenceKind::None).
std::vector<std::vector<glm::dvec3>> referenceFrames(const StudyCase& c) {
  std::vector<std::vector<glm::dvec3>> frames;
  double dt = c.scene.solver.frameSeconds;
  if (c.reference == ReferenceKind::Ode) {
    std::vector<double> times;
    for (uint32_t f = 1; f <= c.frames; ++f) times.push_back(f * dt);
    return hair::solvePlanarChain(c.chain, c.theta0, times);
  }
  if (c.reference == ReferenceKind::Rest) return std::vector<std::vector<glm::dvec3>>(c.frames, c.strand);
  if (c.reference == ReferenceKind::None) return frames;
  hair::ChainState state{c.strand, std::vector<glm::dvec3>(c.strand.size(), glm::dvec3(0.0))};
  std::vector<double> rest, inverseMasses(c.strand.size(), 1.0);
  inverseMasses[0] = 0.0;
  for (size_t i = 1; i < c.strand.size(); ++i) rest.push_back(glm::distance(c.strand[i], c.strand[i - 1]));
  glm::dvec3 rootLocal = c.strand[0];
  auto rootAt = [&](double t) { return glm::dvec3(hair::simulationTransform(c.scene, t) * glm::dvec4(rootLocal, 1.0)); };
  for (uint32_t f = 0; f < c.frames; ++f) {
    hair::xpbdChainAdvance(state, rest, inverseMasses, c.scene.solver.gravity, f * dt, dt, 2000, rootAt); // 120 kHz
    frames.push_back(state.positions);
  }
  return frames;
}

struct StrandView { // strand 0 of a run, in double
  std::vector<glm::dvec3> positions;
  std::vector<double> restLengths, inverseMasses;
};

void measureFrame(StudyResult& result, const StudyCase& c, const std::vector<glm::vec4>& gpu, StrandView& previous,
                  const std::vector<glm::dvec3>* reference, hair::StretchAccumulator& stretch,
                  hair::TrajectoryErrorAccumulator& trajectory, double& initialEnergy) {
  uint32_t count = uint32_t(c.strand.size());
  StrandView now{{}, previous.restLengths, previous.inverseMasses};
  for (uint32_t i = 0; i < count; ++i) now.positions.push_back(glm::dvec3(gpu[i]));
  std::vector<hair::StrandRange> ranges = {{0, count}};
  result.nonFinite += hair::countNonFinite(now.positions);
  hair::addStretchFrame(stretch, now.positions, now.restLengths, ranges);
  if (reference) hair::addTrajectoryFrame(trajectory, now.positions, *reference, now.restLengths, ranges);
  double dt = c.scene.solver.frameSeconds;
  // Potential measured from the lowest point each particle can reach (its arc length below the
  // root), so that E >= 0 and E(t)/E(0) < 1 means energy lost.
  double floor = 0.0, along = 0.0;
  for (uint32_t i = 1; i < count; ++i) {
    along += now.restLengths[i];
    if (now.inverseMasses[i] > 0.0) floor += glm::length(c.scene.solver.gravity) * along / now.inverseMasses[i];
  }
  glm::dvec3 g = c.scene.solver.gravity;
  double energy = hair::realizedEnergy(previous.positions, now.positions, now.inverseMasses, g, dt) + floor;
  if (std::isnan(initialEnergy))
    initialEnergy = hair::realizedEnergy(previous.positions, previous.positions, now.inverseMasses, g, dt) + floor;
  // A strand that starts at its lowest point has E(0) = 0: no ratio then (null in the outputs).
  result.energyRatio = initialEnergy > 1e-3 * floor ? energy / initialEnergy : NAN;
  result.maxSpeed = std::max(result.maxSpeed, hair::maxRealizedSpeed(previous.positions, now.positions, dt));
  hair::Penetration penetration = hair::measurePenetration(now.positions, c.scene.colliders, now.inverseMasses);
  result.penetration = std::max(result.penetration, penetration.maxDepthMeters);
  result.penetrating = std::max(result.penetrating, penetration.count);
  previous = now;
}

StudyResult runOne(const vk::Context& context, const StudyCase& c, const StudyConfig& config,
                   const std::vector<std::vector<glm::dvec3>>& reference) {
  StudyResult result{&c, config};
  hair::Scene scene = c.scene;
  scene.solver.method = config.method;
  scene.solver.damping = config.damping;
  scene.solver.substeps = config.substeps;
  scene.solver.iterations = config.iterations;
  hair::StrandSet set;
  for (uint32_t copy = 0; copy < kCopies; ++copy) hair::addStrand(set, c.strand, hair::simulationTransform(scene, 0.0));
  hair::FramePlan plan = hair::makePlan(scene, set, hair::Mesh{}, 1);
  hair::Simulation simulation = hair::createSimulation(context, plan, set, scene.colliders);
  vk::TimestampPool timestamps = vk::createTimestampPool(context, 2);
  StrandView previous;
  for (uint32_t i = 0; i < c.strand.size(); ++i) {
    previous.positions.push_back(glm::dvec3(set.positions[i]));
    previous.restLengths.push_back(set.restLengths[i]);
    previous.inverseMasses.push_back(set.positions[i].w);
  }
  hair::StretchAccumulator stretch;
  hair::TrajectoryErrorAccumulator trajectory;
  double initialEnergy = NAN;
  std::vector<double> gpuMs, tipX;
  for (uint32_t frame = 0; frame < c.frames; ++frame) {
    VkCommandBuffer cmd = vk::beginOneTimeCommands(context);
    vk::resetTimestamps(cmd, timestamps);
    vk::writeTimestamp(cmd, timestamps, 0, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
    hair::recordSimulation(cmd, context, simulation, hair::frameSteps(scene, frame));
    vk::writeTimestamp(cmd, timestamps, 1, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
    vk::endOneTimeCommands(context, cmd);
    std::vector<double> ms = vk::readTimestampsMs(context, timestamps, 2);
    gpuMs.push_back(ms[1] - ms[0]);
    std::vector<uint8_t> bytes = vk::downloadBuffer(context, simulation.positions);
    std::vector<glm::vec4> gpu(c.strand.size());
    std::memcpy(gpu.data(), bytes.data(), gpu.size() * sizeof(glm::vec4));
    measureFrame(result, c, gpu, previous, reference.empty() ? nullptr : &reference[frame], stretch, trajectory,
                 initialEnergy);
    tipX.push_back(gpu.back().x);
  }
  if (c.reference == ReferenceKind::Ode && c.chain.lengths.size() == 1) {
    double exact = hair::simplePendulumPeriod(c.chain.lengths[0], c.chain.gravity, c.theta0[0]);
    result.periodError = hair::periodFromCrossings(tipX, c.scene.solver.frameSeconds) / exact - 1.0;
  }
  vk::destroyTimestampPool(context, timestamps);
  result.loopCuts = hair::loopProbeCuts(simulation.loopProbe); // each frame waited for its fence
  hair::destroySimulation(context, simulation);
  std::vector<double> timed(gpuMs.begin() + std::min<size_t>(3, gpuMs.size() - 1), gpuMs.end()); // skip JIT warm-up
  result.gpuMedianMs = median(timed);
  result.gpuP95Ms = quantile(timed, 0.95);
  uint32_t segments = uint32_t(c.strand.size()) - 1;
  result.projections = double(config.substeps) * config.iterations * segments * kCopies;
  if (!reference.empty()) {
    result.positionError = hair::positionError(trajectory);
    result.tipError = trajectory.lastTipErrorRelative;
  }
  result.maxStretch = stretch.maxAbsStretch;
  result.rmsStretch = hair::rmsStretch(stretch);
  return result;
}

// The error a plot and the cheapest-configuration search use for a case.
double headlineError(const StudyResult& r) {
  if (r.scene->reference == ReferenceKind::None) return r.penetration / glm::distance(r.scene->strand.front(), r.scene->strand.back());
  return r.positionError;
}

const char* headlineName(const StudyCase& c) {
  return c.reference == ReferenceKind::None ? "max penetration / strand length" : "E_pos (RMS position error / length)";
}

nlohmann::json resultJson(const StudyResult& r) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"scene", r.scene->name}, {"family", r.config.family}, {"solver", hair::solverName(r.config.method)},
          {"substeps", r.config.substeps}, {"iterations", r.config.iterations}, {"s_damping", r.config.damping},
          {"projections_per_frame", r.projections}, {"gpu_ms_median", number(r.gpuMedianMs)},
          {"gpu_ms_p95", number(r.gpuP95Ms)}, {"position_error", number(r.positionError)},
          {"tip_error", number(r.tipError)}, {"max_stretch", number(r.maxStretch)},
          {"rms_stretch", number(r.rmsStretch)}, {"energy_ratio", number(r.energyRatio)},
          {"penetration_max_m", number(r.penetration)}, {"penetration_count", r.penetrating},
          {"period_error", number(r.periodError)},
          {"nan_count", r.nonFinite}, {"max_speed_m_s", number(r.maxSpeed)}};
}

// A CSV field as RFC 4180 writes it: quoted, with its quotes doubled, when it holds a comma, a
// quote or a line break (a family such as "pbd gauss-seidel, iterations").
std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string csvOf(const std::vector<StudyResult>& results) {
  nlohmann::json first = resultJson(results.front());
  std::string csv;
  for (auto it = first.begin(); it != first.end(); ++it) {
    if (it != first.begin()) csv += ',';
    csv += csvField(it.key());
  }
  csv += '\n';
  for (const StudyResult& r : results) {
    nlohmann::json row = resultJson(r);
    for (auto it = row.begin(); it != row.end(); ++it) {
      if (it != row.begin()) csv += ',';
      csv += csvField(it->is_string() ? it->get<std::string>() : it->dump());
    }
    csv += '\n';
  }
  return csv;
}

// The run with the fewest GPU ms whose headline error is under the tolerance, or nullptr.
const StudyResult* cheapestUnderTolerance(const std::vector<StudyResult>& results, const std::string& scene) {
  const StudyResult* best = nullptr;
  for (const StudyResult& r : results)
    if (r.scene->name == scene && headlineError(r) < kTolerance && r.nonFinite == 0 && (!best || r.gpuMedianMs < best->gpuMedianMs))
      best = &r;
  return best;
}

std::string markdownOf(const std::vector<StudyResult>& results, const std::vector<StudyCase>& cases,
                       const std::string& device) {
  std::string md = "# Strands study: error against run time\n\n" + device + ", " + std::to_string(kCopies) +
                   " identical strands per run (the error is of the first).\nTolerance: " + headlineName(cases[0]) +
                   " < 1e-2.\n";
  char line[512];
  for (const StudyCase& c : cases) {
    md += "\n## " + c.name + "\n\n";
    const StudyResult* best = cheapestUnderTolerance(results, c.name);
    if (best) {
      std::snprintf(line, sizeof(line), "Cheapest under the tolerance: **%s, %u substeps, %u iterations** (%.3f ms).\n\n",
                    best->config.family.c_str(), best->config.substeps, best->config.iterations, best->gpuMedianMs);
      md += line;
    } else {
      md += "No configuration is under the tolerance.\n\n";
    }
    md += "| solver | substeps | iterations | projections/frame | GPU ms median | p95 | E_pos | tip | max stretch | E/E0 | "
          "period error | penetration m | NaN | max speed m/s |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const StudyResult& r : results) {
      if (r.scene != &c) continue;
      std::snprintf(line, sizeof(line),
                    "| %s | %u | %u | %.0f | %.3f | %.3f | %.3g | %.3g | %.3g | %.3f | %.3g | %.3g | %llu | %.3g |\n",
                    r.config.family.c_str(), r.config.substeps, r.config.iterations, r.projections, r.gpuMedianMs,
                    r.gpuP95Ms, r.positionError, r.tipError, r.maxStretch, r.energyRatio, r.periodError, r.penetration,
                    (unsigned long long)r.nonFinite, r.maxSpeed);
      md += line;
    }
  }
  return md;
}

std::string plotPath(const std::string& dir, const StudyCase& c, bool byProjections) {
  return dir + "/" + c.name + (byProjections ? "_projections.png" : "_gpu_ms.png");
}

// Every file the study writes into `dir`, in the order writeOutputs writes them (study.json,
// study.csv, study.md, then two plots a case), so that each can be checked before the runs.
std::vector<std::string> outputPaths(const std::string& dir, const std::vector<StudyCase>& cases) {
  std::vector<std::string> paths = {dir + "/study.json", dir + "/study.csv", dir + "/study.md"};
  for (const StudyCase& c : cases)
    for (bool byProjections : {false, true})
      paths.push_back(plotPath(dir, c, byProjections));
  return paths;
}

bool writePlots(const std::vector<StudyResult>& results, const std::vector<StudyCase>& cases, const std::string& dir,
                const std::vector<std::string>& caption, std::string& error) {
  for (const StudyCase& c : cases)
    for (bool byProjections : {false, true}) {
      LogLogPlot plot;
      plot.title = c.name + (byProjections ? ": error against projections per frame" : ": error against GPU time");
      plot.xLabel = byProjections ? "constraint projections per frame" : "GPU ms per frame (median)";
      plot.yLabel = headlineName(c);
      plot.caption = caption;
      plot.caption.push_back(std::to_string(kCopies) + " strands x " + std::to_string(c.strand.size()) +
                             " particles per run, " + std::to_string(c.frames) + " frames at 60 Hz; tolerance 1e-2");
      plot.tolerance = kTolerance;
      std::map<std::string, PlotSeries> series;
      for (const StudyResult& r : results) {
        if (r.scene != &c) continue;
        PlotSeries& curve = series[r.config.family];
        curve.name = r.config.family;
        curve.x.push_back(byProjections ? r.projections : r.gpuMedianMs);
        curve.y.push_back(headlineError(r));
      }
      for (auto& [name, curve] : series) plot.series.push_back(curve);
      if (!writeLogLogPlot(plotPath(dir, c, byProjections), plot, error)) return false;
    }
  return true;
}

bool writeOutputs(const std::vector<StudyResult>& results, const std::vector<StudyCase>& cases,
                  const vk::Context& context, const std::string& dir, std::string& error) {
  Host host = thisHost();
  std::vector<std::string> caption = {deviceLine(context.deviceName, context.driverName), "host: " + hostLine(host)};
  nlohmann::json json = {{"device", context.deviceName}, {"driver", context.driverName},
                         {"host", hostJson(host)},       {"strands_per_run", kCopies},
                         {"tolerance", kTolerance},      {"runs", nlohmann::json::array()}};
  for (const StudyResult& r : results) json["runs"].push_back(resultJson(r));
  for (const StudyCase& c : cases)
    if (const StudyResult* best = cheapestUnderTolerance(results, c.name))
      json["cheapest_under_tolerance"][c.name] = resultJson(*best);
  std::vector<std::string> paths = outputPaths(dir, cases);
  return writeFileAtomic(paths[0], json.dump(2) + "\n", error) && writeFileAtomic(paths[1], csvOf(results), error) &&
         writeFileAtomic(paths[2], markdownOf(results, cases, caption[0] + ", " + caption[1]), error) &&
         writePlots(results, cases, dir, caption, error);
}

// Why the output folder cannot be used ("" when it can); it is made if missing.
std::string whyNoFolder(const std::string& dir) {
  if (mkdir(dir.c_str(), 0755) == 0) return "";
  if (errno != EEXIST) return "--out " + dir + ": cannot create the folder (" + std::strerror(errno) + ")";
  struct stat info;
  if (stat(dir.c_str(), &info) != 0 || !S_ISDIR(info.st_mode)) return "--out " + dir + ": exists and is not a folder";
  return "";
}

} // namespace

int runStudy(const Options& options) {
  std::string error = whyNoFolder(options.out);
  if (!error.empty()) {
    std::fprintf(stderr, "strands study: %s\n", error.c_str());
    return kExitUsage;
  }
  std::vector<StudyCase> cases = studyCases(options.quick);
  if (int status = refuseUnwritable(outputPaths(options.out, cases), "study"); status >= 0) return status;
  vk::Context context;
  if (!vk::createInstance(context, options.context, error) || !vk::createDevice(context, options.context, VK_NULL_HANDLE, error)) {
    std::fprintf(stderr, "strands study: %s\n", error.c_str());
    vk::destroyContext(context);
    return options.context.deviceIndex >= 0 ? kExitUsage : kExitFailure;
  }
  printDeviceAndHost(context);
  std::vector<StudyConfig> configs = studyConfigs(options.quick);
  std::vector<StudyResult> results;
  size_t total = cases.size() * configs.size(), done = 0;
  for (const StudyCase& c : cases) {
    std::vector<std::vector<glm::dvec3>> reference = referenceFrames(c);
    for (const StudyConfig& config : configs) {
      results.push_back(runOne(context, c, config, reference));
      const StudyResult& r = results.back();
      std::printf("[%zu/%zu] %s, %s, %u substeps, %u iterations: %.3f ms, error %.3g\n", ++done, total, c.name.c_str(),
                  config.family.c_str(), config.substeps, config.iterations, r.gpuMedianMs, headlineError(r));
      std::fflush(stdout);
      if (std::string cut = loopLimitError(context, r.loopCuts, 0); !cut.empty()) {
        std::fprintf(stderr, "strands study: that run: %s; nothing was written\n", cut.c_str());
        vk::destroyContext(context);
        return kExitFailure;
      }
    }
  }
  bool written = writeOutputs(results, cases, context, options.out, error);
  vk::destroyContext(context);
  if (!written) {
    std::fprintf(stderr, "strands study: %s\n", error.c_str());
    return kExitFailure;
  }
  std::printf("wrote %s/study.csv, study.json, study.md and %zu plots\n", options.out.c_str(), cases.size() * 2);
  return kExitOk;
}

} // namespace app
