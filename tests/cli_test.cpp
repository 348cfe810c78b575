// The strands executable as a user runs it: bad input gets one clear message and status 2,
// bench writes the JSON it promises, and view presents frames in a real window under Xvfb.
#include "support.h"

#include "commands.h"
#include "host.h"
#include "sweep.h"

#include <nlohmann/json.hpp>

#include "vk/image_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

namespace {

using namespace test;

void expectUsageError(const std::string& arguments, const std::string& message) {
  CommandResult result = runStrands(arguments);
  EXPECT_EQ(result.status, 2) << arguments << "\n" << result.output;
  EXPECT_NE(result.output.find(message), std::string::npos)
      << arguments << "\nexpected: " << message << "\ngot: " << result.output;
}

// A fresh, empty folder under the test output folder.
std::string freshFolder(const std::string& name) {
  std::string dir = std::string(STRANDS_TEST_OUTPUT_DIR) + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Cli, BadInputIsAClearErrorWithStatusTwo) {
  expectUsageError("", "usage: strands <command>");
  expectUsageError("frobnicate", "strands: unknown command 'frobnicate' (commands: view, render, bench, plan, study)");
  expectUsageError("render --bogus", "strands render: unknown option '--bogus'");
  expectUsageError("render --json x.json", "strands render: unknown option '--json'");
  expectUsageError("render --out", "strands render: --out needs a value (PATH)");
  expectUsageError("render --out ''", "strands render: --out: must be a path (got '')");
  expectUsageError("render --out shot.jpg",
                   "strands render: --out: 'shot.jpg' does not end in .png (render writes a PNG)");
  expectUsageError("render --out png", "strands render: --out: 'png' does not end in .png (render writes a PNG)");
  expectUsageError("bench --json ''", "strands bench: --json: must be a path (got '')");
  expectUsageError("study --out ''", "strands study: --out: must be a path (got '')");
  expectUsageError("render --frames -3", "strands render: --frames: must be a positive integer (got '-3')");
  expectUsageError("render --frames 3x", "strands render: --frames: must be a positive integer (got '3x')");
  expectUsageError("render --strands 100000000",
                   "strands render: --strands: must be at most 67108864 (got '100000000')");
  expectUsageError("bench --frames 99999999999999999999",
                   "strands bench: --frames: must be at most 10000000 (got '99999999999999999999')");
  expectUsageError("bench --width 8", "strands bench: --width: must be an integer from 16 to 16384 (got '8')");
  expectUsageError("bench --sweep --strands 10", "strands bench: --strands: --sweep sets the scene, the strand and "
                                                 "particle counts, the image sizes, the paths and the warm-up");
  expectUsageError("bench --sweep --scene '" STRANDS_SCENE_DIR "/sintel.json'", "strands bench: --scene: --sweep sets");
  expectUsageError("render --damping 1.5", "strands render: --damping: must be at least 0 and at most 1 (got '1.5')");
  expectUsageError("render --dt 0", "strands render: --dt: must be at least 1e-06 and at most 1 (got '0')");
  expectUsageError("render --dt 1e-300", "strands render: --dt: must be at least 1e-06 and at most 1 (got '1e-300')");
  expectUsageError("render --dt 0.5 --gravity 0,-10000,0",
                   "strands render: --dt, --gravity: a frame of 0.5 s in substeps of at most 0.000261008 s "
                   "(max_substep 0.00833333 s, shortened for gravity of 10000 m/s^2) needs 1916 substeps, more than "
                   "the limit of 1000 (solver.max_substep)");
  expectUsageError("render --dt nan", "strands render: --dt: must be a finite number (got 'nan')");
  // A positive value must reach the GPU's float as one, as in a scene file.
  expectUsageError("plan --length 1e-46",
                   "strands plan: --length: '1e-46' is too small for the GPU's 32-bit float (smallest normal 1.2e-38)");
  expectUsageError("plan --length 1e-999", "strands plan: --length: is out of a 64-bit float's range (got '1e-999')");
  expectUsageError("render --gravity 0,inf,0",
                   "strands render: --gravity: component 2 must be a finite number (got 'inf')");
  expectUsageError("render --gravity 1,2", "strands render: --gravity: must be three numbers x,y,z (got '1,2')");
  expectUsageError("render --gravity 0,0,0,", "strands render: --gravity: must be three numbers x,y,z (got '0,0,0,')");
  expectUsageError("render --gravity ,0,0", "strands render: --gravity: component 1 must be a finite number (got '')");
  expectUsageError("render --particles 1", "strands render: --particles: must be an integer from 2 to 4096 (got '1')");
  expectUsageError("render --pinned 0", "strands render: --pinned: must be an integer from 1 to 4096 (got '0')");
  expectUsageError("plan --scene '" STRANDS_SCENE_DIR "/sintel.json' --pinned 2",
                   "strands plan: --pinned: the scene is static (solver.simulate is false)");
  expectUsageError("plan --particles 8 --pinned 9",
                   "strands plan: --pinned, --particles: 9 pinned particles is more than the 8 particles of a strand");
  expectUsageError("render --strands 40000000 --particles 16",
                   "strands render: --strands x --particles: 640000000 particles is more than the limit");
  expectUsageError("render --device 99 --frames 1", "strands render: --device: no device 99");
  expectUsageError("plan --scene '" STRANDS_SCENE_DIR "/sintel.json' --strands 10",
                   "strands plan: --strands: the scene's strands come from a file (strands.source is \"file\")");
  expectUsageError("render --width 16384 --height 16384 --strands 10 --frames 1", "strands render: the scene needs");
  // Auto keeps the geometry shader there (above); asked for, the compute rasterizer's keys do not fit.
  expectUsageError("render --width 16384 --height 16384 --strands 10 --frames 1 --expansion compute",
                   "strands render: the scene's visibility buffer needs 8589934592 bytes, more than the device's "
                   "largest storage buffer");
  expectUsageError("render --expansion mesh", "--expansion: must be auto, geometry, vertex or compute (got 'mesh')");
  expectUsageError("plan --scene /no/such.json", "strands plan: /no/such.json: cannot open the scene file");
  // Each flag once: the last had silently won.
  expectUsageError("render --frames 1 --frames 2", "strands render: --frames given twice");
  expectUsageError("render --out a.png --strands 10 --out b.png", "strands render: --out given twice");
  expectUsageError("render --scene /no/a.json --scene /no/b.json", "strands render: --scene given twice");
  expectUsageError("bench --validate --validate", "strands bench: --validate given twice");
  expectUsageError("bench --quick --frames 1", "strands bench: --quick needs --sweep for bench");
  expectUsageError(
      "bench --cpu-seconds 5 --frames 1",
      "strands bench: --cpu-seconds needs --cpu-baseline or --sweep (it budgets the CPU baseline's frames)");
  expectUsageError("bench --cpu-baseline --cpu-seconds -1", "strands bench: --cpu-seconds:");
  // study runs its own scenes: --scene is not one of its options, whether or not the file is there.
  expectUsageError("study --scene /no/such.json", "strands study: unknown option '--scene'");
  expectUsageError("study --scene '" STRANDS_SCENE_DIR "/default.json'", "strands study: unknown option '--scene'");
}

// An input that is no file to read whole is refused, saying what it is: a folder had been read as
// "not valid JSON ... unexpected end of input", and /dev/zero until memory ran out. The scene's
// asset files go through the same reader.
TEST(Cli, AnInputThatIsNotAFileIsRefused) {
  expectUsageError("plan --scene '" STRANDS_SCENE_DIR "'",
                   "strands plan: " STRANDS_SCENE_DIR ": cannot read the scene file: is a directory");
  expectUsageError("plan --scene /dev/zero",
                   "strands plan: /dev/zero: cannot read the scene file: not a regular file (a character device)");
  std::string dir = freshFolder("device_inputs");
  std::filesystem::create_symlink("/dev/zero", dir + "/zero.tfx");
  std::filesystem::create_symlink("/dev/zero", dir + "/zero.glb");
  std::ofstream(dir + "/hair.json") << R"({"strands": {"source": "file", "file": "zero.tfx"}})";
  std::ofstream(dir + "/head.json") << R"({"head": {"shape": "mesh", "mesh": "zero.glb"}})";
  expectUsageError("plan --scene '" + dir + "/hair.json'",
                   "zero.tfx: cannot read: not a regular file (a character device)");
  expectUsageError("plan --scene '" + dir + "/head.json'",
                   "zero.glb: cannot read: not a regular file (a character device)");
}

TEST(Cli, HelpListsTheOptionsAndSucceeds) {
  CommandResult result = runStrands("render --help");
  EXPECT_EQ(result.status, 0);
  EXPECT_NE(result.output.find("usage: strands render [options]"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("--out PATH"), std::string::npos) << result.output;
}

// A strand of which one substep is more loop passes than lavapipe lets a shader invocation make
// (65535, after which it ends every loop silently) is refused there, before anything runs.
TEST(Cli, AStepLavapipeWouldCutShortIsRefused) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/xpbd_1000_iterations.json";
  std::ofstream(path) << R"({"solver": {"method": "xpbd", "iterations": 1000}})";
  CommandResult result = runStrands("render --scene '" + path + "' --particles 128 --strands 10 --frames 1 --width 16 "
                                    "--height 16 --out '" + path + ".png'");
  if (result.status == 0 && result.output.find("device: llvmpipe") == std::string::npos)
    GTEST_SKIP() << "not lavapipe: " << result.output;
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("strands render: xpbd with 1000 iterations, 128 particles per strand and 1 collider "
                               "takes about 129033 loop passes in one strand's shader invocation for a single "
                               "substep; llvmpipe"),
            std::string::npos)
      << result.output;
  EXPECT_NE(result.output.find("stops every loop of an invocation after 65535, which would leave the strands "
                               "half-stepped (61425 are allowed"),
            std::string::npos)
      << result.output;
  EXPECT_FALSE(std::ifstream(path + ".png").good());
}

// A frame lavapipe's loop limit splits says so, in the scene line and in the bench JSON: XPBD with
// 300 iterations x 14 substeps goes in dispatches of 12 and 2 there (one elsewhere).
TEST(Cli, ASplitFrameIsReported) {
  std::string scene = std::string(STRANDS_TEST_OUTPUT_DIR) + "/xpbd_300_iterations.json";
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/split.json";
  std::ofstream(scene) << R"({"solver": {"method": "xpbd", "iterations": 300, "substeps": 14}})";
  CommandResult result = runStrands("bench --scene '" + scene +
                                    "' --strands 10 --frames 1 --warmup 0 --width 16 "
                                    "--height 16 --json '" +
                                    path + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  nlohmann::json json = nlohmann::json::parse(std::ifstream(path));
  EXPECT_EQ(json["substeps"], 14);
  EXPECT_EQ(json["dftl_stages"], 0); // XPBD steps its substeps one at a time
  if (result.output.find("device: llvmpipe") == std::string::npos) {
    EXPECT_EQ(json["dispatches_per_frame"], 1) << result.output;
    return;
  }
  EXPECT_EQ(json["substeps_per_dispatch"], 12);
  EXPECT_EQ(json["dispatches_per_frame"], 2);
  EXPECT_NE(result.output.find("14 substeps of 1.19 ms in 2 dispatches of up to 12 (the device's loop limit)"),
            std::string::npos)
      << result.output;
}

// A one-frame render of 10 strands at 64x64 with `flags`, for what its scene line says.
CommandResult smallRender(const std::string& flags) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/scene_line.png";
  CommandResult result =
      runStrands("render --frames 1 --strands 10 --width 64 --height 64 " + flags + " --out '" + path + "'");
  EXPECT_EQ(result.status, 0) << result.output;
  return result;
}

// A static scene (solver.simulate false, as sintel.json) runs no solver, so the solver's overrides
// are refused, where they had been taken and changed nothing.
TEST(Cli, SolverOverridesOfAStaticSceneAreRefused) {
  std::string scene = freshFolder("static_scene") + "/static.json";
  std::ofstream(scene) << R"({"solver": {"simulate": false}})";
  for (std::string flag : {"--substeps 8", "--damping 0.5", "--gravity 0,-100,0", "--dt 0.5"})
    expectUsageError("render --frames 1 --scene '" + scene + "' " + flag,
                     "strands render: " + flag.substr(0, flag.find(' ')) +
                         ": the scene is static (solver.simulate is false), so there is no simulation to set");
  expectUsageError("plan --substeps 8 --scene '" + scene + "'", "strands plan: --substeps: the scene is static");
}

// The scene line of a static scene says so, where it had given the substeps of a solver never run.
TEST(Cli, TheSceneLineSaysWhenTheSceneIsStatic) {
  std::string scene = freshFolder("static_scene_line") + "/static.json";
  std::ofstream(scene) << R"({"solver": {"simulate": false}})";
  CommandResult result = smallRender("--scene '" + scene + "'");
  EXPECT_NE(result.output.find("scene: 10 strands, 160 particles, static (no simulation pass), 64x64"),
            std::string::npos)
      << result.output;
}

// The scene line says how many particles a strand pins where that is more than its root, and with
// DFTL (or FTL), which has no bending stiffness, a note points to the bend that leaves at the pins'
// end and to the solver that keeps it smooth; XPBD gets no note, and one pin nothing.
TEST(Cli, TheSceneLineSaysWhatThePinsDo) {
  const std::string note = "note: the dftl solver has no bending stiffness, so a strand bends sharply where its free "
                           "part hangs from its pinned part (README, known limits); solver.method \"xpbd\" with "
                           "solver.bending true keeps the bend smooth";
  CommandResult result = smallRender("--pinned 3");
  EXPECT_NE(result.output.find("scene: 10 strands, 160 particles, up to 3 particles pinned a strand, 4 substeps"),
            std::string::npos)
      << result.output;
  EXPECT_NE(result.output.find(note), std::string::npos) << result.output;
  result = smallRender("");
  EXPECT_EQ(result.output.find("pinned"), std::string::npos) << result.output;
  std::string scene = freshFolder("pinned_scene_line") + "/xpbd.json";
  std::ofstream(scene) << R"({"solver": {"method": "xpbd", "bending": true}})";
  result = smallRender("--pinned 3 --scene '" + scene + "'");
  EXPECT_NE(result.output.find("up to 3 particles pinned a strand"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("note:"), std::string::npos) << result.output;
}

// The scene line gives the substeps the frame takes, with the guard's share.
TEST(Cli, TheSceneLineSaysWhenTheGuardAddsSubsteps) {
  CommandResult result = smallRender("--dt 0.05");
  EXPECT_NE(result.output.find("6 substeps of 8.333 ms (raised from 4 by solver.max_substep)"), std::string::npos)
      << result.output;
}

// The scene line gives the MSAA samples used, and when the device has fewer than were asked for,
// says so: 8 asked is the device's highest count up to 8 (lavapipe: 4 of 1 and 4).
TEST(Cli, TheSceneLineSaysWhenTheDeviceHasFewerSamples) {
  CommandResult result = smallRender("--msaa 8");
  if (result.output.find("64x64, 8x MSAA\n") == std::string::npos) {
    EXPECT_NE(result.output.find("x MSAA (8 asked; "), std::string::npos) << result.output;
    EXPECT_NE(result.output.find(" offers 1"), std::string::npos) << result.output;
  }
  if (result.output.find("llvmpipe") != std::string::npos) {
    EXPECT_NE(result.output.find("64x64, 4x MSAA (8 asked; "), std::string::npos) << result.output;
  }
  result = smallRender("--msaa 1");
  EXPECT_NE(result.output.find("64x64, 1x MSAA\n"), std::string::npos) << result.output;
}

// An output that cannot be written is refused before the run (status 2), and nothing is written.
TEST(Cli, AFailedWriteLeavesNoFile) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/no-such-dir/out.png";
  CommandResult result = runStrands("render --frames 2 --strands 10 --width 64 --height 64 --out '" + path + "'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(path + ": cannot write (No such file or directory)"), std::string::npos)
      << result.output;
  EXPECT_EQ(result.output.find("simulation:"), std::string::npos) << "refused before the run: " << result.output;
  EXPECT_FALSE(std::ifstream(path).good());
  std::string json = std::string(STRANDS_TEST_OUTPUT_DIR) + "/no-such-dir/bench.json";
  result = runStrands("bench --frames 2 --json '" + json + "'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(json + ": cannot write (No such file or directory)"), std::string::npos)
      << result.output;
  result = runStrands("bench --sweep --quick --json '" + json + "'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(json + ": cannot write (No such file or directory)"), std::string::npos)
      << result.output;
  result = runStrands("render --frames 2 --out '" + freshFolder("folder.png") + "'"); // a folder
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(": cannot write (Is a directory)"), std::string::npos) << result.output;
}

// The smallest runs that write an output, each followed by the output's flag.
const char* const kSmallOutputRuns[] = {"render --frames 1 --strands 10 --width 16 --height 16 --out",
                                        "bench --frames 1 --warmup 0 --strands 10 --width 16 --height 16 --json",
                                        "bench --sweep --quick --frames 1 --json"};

// An output that exists and is not a regular file is refused before the run and left as it is: the
// rename had replaced it with a regular file (as root, `render --out /dev/null` replaced /dev/null).
TEST(Cli, AnOutputThatIsNotARegularFileIsRefused) {
  std::string fifo = freshFolder("fifo_output") + "/fifo.png"; // a name every command takes
  ASSERT_EQ(mkfifo(fifo.c_str(), 0666), 0) << std::strerror(errno);
  for (const char* run : kSmallOutputRuns) {
    CommandResult result = runStrands(std::string(run) + " '" + fifo + "'");
    EXPECT_EQ(result.status, 2) << run << "\n" << result.output;
    EXPECT_NE(result.output.find(fifo + ": not a regular file (a FIFO), so it is not replaced"), std::string::npos)
        << run << "\n"
        << result.output;
    EXPECT_EQ(result.output.find("simulation"), std::string::npos) << "refused before the run: " << result.output;
    EXPECT_TRUE(std::filesystem::is_fifo(fifo)) << run;
  }
}

// A folder that takes no new file is refused before the run, with the OS's reason, also as root:
// access(W_OK) had allowed /sys to root, and the write failed after the frames (status 1).
TEST(Cli, AnOutputFolderThatTakesNoFileIsRefused) {
  for (const char* run : kSmallOutputRuns) {
    CommandResult result = runStrands(std::string(run) + " /sys/strands_output.png");
    EXPECT_EQ(result.status, 2) << run << "\n" << result.output;
    EXPECT_NE(result.output.find("/sys/strands_output.png: cannot write ("), std::string::npos) << result.output;
    EXPECT_EQ(result.output.find("simulation"), std::string::npos) << "refused before the run: " << result.output;
    EXPECT_FALSE(std::filesystem::exists("/sys/strands_output.png")) << run;
  }
}

// Every file a run writes is checked before the runs, not only the one named: the sweep's Markdown
// beside its JSON, and each of the study's files, which had been found only after the whole study
// (status 1). The study's folder says why it cannot be had.
TEST(Cli, EveryOutputIsCheckedBeforeTheRuns) {
  std::string dir = freshFolder("every_output");
  std::filesystem::create_directory(dir + "/sweep.md");
  CommandResult result = runStrands("bench --sweep --quick --frames 1 --json '" + dir + "/sweep.json'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(dir + "/sweep.md: cannot write (Is a directory)"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("bandwidth probe"), std::string::npos) << "refused before the rows: " << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/sweep.json"));

  std::filesystem::create_directory(dir + "/study");
  std::filesystem::create_directory(dir + "/study/study.json");
  result = runStrands("study --quick --out '" + dir + "/study'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("strands study: " + dir + "/study/study.json: cannot write (Is a directory)"),
            std::string::npos)
      << result.output;
  EXPECT_EQ(result.output.find("[1/"), std::string::npos) << "refused before the runs: " << result.output;
  std::filesystem::remove(dir + "/study/study.json");
  std::string plot = dir + "/study/driven_root_projections.png";
  ASSERT_EQ(mkfifo(plot.c_str(), 0666), 0) << std::strerror(errno);
  result = runStrands("study --quick --out '" + dir + "/study'");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find(plot + ": not a regular file (a FIFO), so it is not replaced"), std::string::npos)
      << result.output;
  EXPECT_EQ(result.output.find("[1/"), std::string::npos) << "refused before the runs: " << result.output;
  EXPECT_TRUE(std::filesystem::is_fifo(plot));
  EXPECT_EQ(std::vector<std::filesystem::path>(std::filesystem::directory_iterator(dir + "/study"), {}),
            std::vector<std::filesystem::path>{plot})
      << "nothing was written";

  std::ofstream(dir + "/a_file") << "kept";
  expectUsageError("study --out '" + dir + "/a_file'",
                   "strands study: --out " + dir + "/a_file: exists and is not a folder");
  std::string kept;
  std::ifstream(dir + "/a_file") >> kept;
  EXPECT_EQ(kept, "kept");
  expectUsageError("study --out '" + dir + "/missing/study'",
                   "strands study: --out " + dir +
                       "/missing/study: cannot create the folder (No such file or directory)");
}

// An output that is a symbolic link is written through, as a shell's `>` writes: the link's target
// (here relative to the link, and once not there yet) gets the new content, and the link stays a link.
TEST(Cli, AnOutputLinkIsWrittenThrough) {
  std::string dir = freshFolder("linked_output");
  std::ofstream(dir + "/image.png") << "old";
  std::filesystem::create_symlink("image.png", dir + "/image_link.png");
  std::filesystem::create_symlink("new.png", dir + "/new_link.png");
  for (const char* name : {"image", "new"}) {
    std::string link = dir + "/" + name + "_link.png";
    CommandResult result = runStrands(std::string(kSmallOutputRuns[0]) + " '" + link + "'");
    ASSERT_EQ(result.status, 0) << result.output;
    EXPECT_TRUE(std::filesystem::is_symlink(link)) << link;
    vk::Rgba8Image image;
    std::string error;
    EXPECT_TRUE(vk::readPng(dir + "/" + name + ".png", image, error)) << error;
    EXPECT_EQ(image.width, 16u);
  }
  std::ofstream(dir + "/bench.json") << "old";
  std::filesystem::create_symlink(dir + "/bench.json", dir + "/bench_link.json"); // an absolute target
  CommandResult result = runStrands(std::string(kSmallOutputRuns[1]) + " '" + dir + "/bench_link.json'");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_TRUE(std::filesystem::is_symlink(dir + "/bench_link.json"));
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir + "/bench.json"))["strands"], 10);
}

TEST(Cli, BenchWritesMedianAndP95PerPass) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/bench.json";
  std::remove(path.c_str());
  CommandResult result = runStrands("bench --validate --diagnostics --frames 6 --warmup 2 --strands 300 --width 160 "
                                    "--height 90 --json '" +
                                    path + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  std::ifstream file(path);
  nlohmann::json json = nlohmann::json::parse(file);
  EXPECT_FALSE(json["device"].get<std::string>().empty());
  EXPECT_FALSE(json["driver"].get<std::string>().empty());
  EXPECT_EQ(json["host"], app::hostJson(app::thisHost()));
  EXPECT_NE(result.output.find("\nhost: " + app::hostLine(app::thisHost()) + "\n"), std::string::npos) << result.output;
  EXPECT_EQ(json["strands"], 300);
  EXPECT_EQ(json["particles"], 300 * 16);
  EXPECT_EQ(json["substeps"], 4);
  EXPECT_EQ(json["substeps_per_dispatch"], 4); // the default scene: one dispatch a frame, on any device
  EXPECT_EQ(json["dispatches_per_frame"], 1);
  EXPECT_EQ(json["dftl_stages"], 4);
  EXPECT_EQ(json["scene"]["solver"]["method"], "dftl");
  EXPECT_EQ(json["scene"]["strands"]["count"], 300);
  EXPECT_EQ(json["scene"]["output"]["expansion"], json["expansion"]);
  EXPECT_NE(json["expansion"], "auto"); // the path the run took
  for (const char* pass : {"simulation", "rendering"}) {
    double median = json["passes"][pass]["median_ms"], p95 = json["passes"][pass]["p95_ms"];
    EXPECT_GT(median, 0.0) << pass;
    EXPECT_GE(p95, median) << pass;
    EXPECT_EQ(json["passes"][pass]["frames"], 6) << pass;
  }
  // The rendering's parts, each with its own median and p95 over the same frames, and in the table.
  std::vector<std::string> names;
  for (const auto& part : json["passes"]["rendering"]["parts"]) {
    names.push_back(part["name"]);
    double median = part["median_ms"], p95 = part["p95_ms"];
    EXPECT_GT(median, 0.0) << names.back();
    EXPECT_GE(p95, median) << names.back();
    EXPECT_LT(median, json["passes"]["rendering"]["p95_ms"].get<double>()) << names.back();
    EXPECT_NE(result.output.find("\n  " + names.back() + " "), std::string::npos) << result.output;
  }
  if (json["expansion"] == "compute")
    EXPECT_EQ(names, (std::vector<std::string>{"raster", "head", "resolve"}));
  else
    EXPECT_TRUE(names.empty());
  // The GPU's diagnostics of the default scene (DFTL, lengths exact, collider resolved, at rest at first).
  const nlohmann::json& diagnostics = json["diagnostics"];
  EXPECT_LT(diagnostics["max_stretch"].get<double>(), 1e-5);
  EXPECT_LT(diagnostics["max_penetration_m"].get<double>(), 1e-4);
  EXPECT_EQ(diagnostics["nan_resets"], 0);
  EXPECT_EQ(diagnostics["teleport_resets"], 0);
  EXPECT_GT(diagnostics["max_speed_m_s"].get<double>(), 0.1); // the strands are falling
  EXPECT_LT(diagnostics["max_speed_m_s"].get<double>(), 20.0);
  EXPECT_GT(diagnostics["energy_ratio"].get<double>(), 0.0);
  EXPECT_LT(diagnostics["energy_ratio"].get<double>(), 1.05); // DFTL does not create energy
}

// A static scene (no gravity, no head motion) has no simulation pass, so no diagnostics: the bench
// says so, and its JSON holds null, where it printed zeros and an energy ratio of NaN.
TEST(Cli, BenchDiagnosticsOfAStaticSceneAreNone) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/static.json", out = path + ".bench.json";
  std::ofstream(path) << R"({"solver": {"gravity": [0, 0, 0]}, "animation": {"type": "none"}})";
  CommandResult result = runStrands("bench --diagnostics --frames 2 --warmup 0 --strands 10 --width 32 --height 32 "
                                    "--scene '" + path + "' --json '" + out + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("diagnostics: none, the scene is static"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("nan"), std::string::npos) << result.output;
  std::ifstream file(out);
  EXPECT_TRUE(nlohmann::json::parse(file)["diagnostics"].is_null());
}

// The CPU baseline times the same step (the reference, in float as on the GPU) on one thread and on
// all of them, and the same frames as the GPU: after the warm-up frame, from frame 1; as many as the
// GPU's (up to 10) within --cpu-seconds, and at least 3.
TEST(Cli, BenchTimesTheCpuBaseline) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/bench_cpu.json";
  CommandResult result = runStrands("bench --cpu-baseline --frames 4 --warmup 1 --strands 200 --width 64 --height 64 "
                                    "--json '" +
                                    path + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  std::ifstream file(path);
  nlohmann::json cpu = nlohmann::json::parse(file)["cpu_baseline"];
  EXPECT_EQ(cpu["precision"], "float");
  EXPECT_EQ(cpu["first_frame"], 1);
  EXPECT_GT(cpu["one_thread_ms"].get<double>(), 0.0);
  EXPECT_GT(cpu["all_threads_ms"].get<double>(), 0.0);
  EXPECT_GE(cpu["threads"].get<int>(), 1);
  EXPECT_GT(cpu["gpu_speedup_over_one_thread"].get<double>(), 0.0);
  EXPECT_EQ(cpu["frames"], 4);
  EXPECT_EQ(cpu["budget_seconds"], 10.0);

  result = runStrands("bench --cpu-baseline --cpu-seconds 0 --frames 6 --warmup 1 --strands 200 --width 64 "
                      "--height 64 --json '" +
                      path + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  std::ifstream budgeted(path);
  nlohmann::json bench = nlohmann::json::parse(budgeted);
  EXPECT_EQ(bench["cpu_baseline"]["frames"], 3); // the least; the GPU timed 6
  EXPECT_EQ(bench["cpu_baseline"]["budget_seconds"], 0.0);
  EXPECT_EQ(bench["passes"]["simulation"]["frames"], 6);
}

// The sweep's JSON is an interface for scripts: its keys are checked, and its numbers are sane.
TEST(Cli, BenchSweepWritesTheStableJson) {
  std::string path = std::string(STRANDS_TEST_OUTPUT_DIR) + "/sweep.json";
  CommandResult result = runStrands("bench --sweep --quick --validate --frames 3 --json '" + path + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  std::ifstream file(path);
  nlohmann::json sweep = nlohmann::json::parse(file);
  EXPECT_FALSE(sweep["device"].get<std::string>().empty());
  EXPECT_FALSE(sweep["driver"].get<std::string>().empty());
  EXPECT_EQ(sweep["host"], app::hostJson(app::thisHost()));
  EXPECT_GT(sweep["bandwidth_probe_bytes_per_second"].get<double>(), 1e8);
  EXPECT_EQ(sweep["cpu_seconds"], 10.0);
  // The settings every row shares: the built-in scene's solver, and the MSAA asked for.
  EXPECT_EQ(sweep["scene"]["solver"]["method"], "dftl");
  EXPECT_EQ(sweep["scene"]["solver"]["substeps"], 4);
  EXPECT_EQ(sweep["scene"]["output"]["msaa"], 4);
  ASSERT_EQ(sweep["simulation"].size(), 4u);
  for (const auto& row : sweep["simulation"]) {
    for (const char* key : {"strands", "particles_per_strand", "median_ms", "p95_ms", "particles_per_second",
                            "bandwidth_fraction", "cpu_1thread_ms", "cpu_all_threads_ms"})
      ASSERT_TRUE(row.contains(key)) << key;
    EXPECT_EQ(row["particles"], row["strands"].get<int>() * row["particles_per_strand"].get<int>());
    EXPECT_GE(row["p95_ms"].get<double>(), row["median_ms"].get<double>());
    EXPECT_GT(row["bandwidth_fraction"].get<double>(), 0.0);
    EXPECT_GT(row["cpu_1thread_ms"].get<double>(), 0.0);
    EXPECT_EQ(row["cpu_precision"], "float");
    EXPECT_EQ(row["cpu_first_frame"], 3); // after the sweep's 3 warm-up frames, as the GPU's
    EXPECT_EQ(row["cpu_frames"], 3);      // every one the GPU timed, within the budget
  }
  std::string stem = path.substr(0, path.size() - 5);
  std::stringstream markdown;
  markdown << std::ifstream(stem + ".md").rdbuf();
  EXPECT_NE(markdown.str().find(", host: " + app::hostLine(app::thisHost()) + "\n"), std::string::npos)
      << markdown.str();
  ASSERT_EQ(sweep["rendering"].size(), 6u); // quick: 1k strands x 2 resolutions x 3 expansions
  std::map<std::string, int> expansions;
  for (const auto& row : sweep["rendering"]) {
    for (const char* key : {"strands", "width", "height", "expansion", "median_ms", "p95_ms", "particles_per_second",
                            "bandwidth_fraction"})
      ASSERT_TRUE(row.contains(key)) << key;
    ++expansions[row["expansion"].get<std::string>()];
    // The compute rasterizer's rows part its frame; the others' frame is one render pass.
    std::vector<std::string> parts;
    for (const auto& part : row["parts"])
      parts.push_back(part["name"]);
    std::vector<std::string> expected;
    if (row["expansion"] == "compute") expected = {"raster", "head", "resolve"};
    EXPECT_EQ(parts, expected) << row["expansion"];
    // The markdown's row ends with its parts' medians, its particles per second and its bandwidth
    // fraction.
    std::string medians = app::renderingPartsText(row["parts"]);
    char tail[160];
    std::snprintf(tail, sizeof(tail), " | %s | %.3g | %.1f%% |\n",
                  medians.empty() ? "one render pass" : medians.c_str(), row["particles_per_second"].get<double>(),
                  100.0 * row["bandwidth_fraction"].get<double>());
    EXPECT_NE(markdown.str().find(tail), std::string::npos) << tail << markdown.str();
  }
  EXPECT_EQ(expansions, (std::map<std::string, int>{{"geometry", 2}, {"vertex", 2}, {"compute", 2}}));

  // The plots are of the JSON's rows: the rendering one has a curve for each path and size, through
  // the rows' medians, and both PNGs are those plots, pixel for pixel.
  app::LogLogPlot rendering = app::sweepRenderingPlot(sweep);
  ASSERT_EQ(rendering.series.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    const auto& row = sweep["rendering"][i];
    std::string name = row["expansion"].get<std::string>() + ", " + std::to_string(row["width"].get<int>()) + "x" +
                       std::to_string(row["height"].get<int>()) + ", 4x MSAA";
    EXPECT_EQ(rendering.series[i].name, name);
    EXPECT_EQ(rendering.series[i].x, std::vector<double>{1000.0});
    EXPECT_EQ(rendering.series[i].y, std::vector<double>{row["median_ms"].get<double>()});
  }
  EXPECT_EQ(rendering.caption.back(), "the built-in scene's hair and camera, 16 particles per strand");
  for (auto [file, plot] :
       {std::pair{"_simulation.png", app::sweepSimulationPlot(sweep)}, std::pair{"_rendering.png", rendering}}) {
    vk::Rgba8Image image;
    std::string error;
    ASSERT_TRUE(vk::readPng(stem + file, image, error)) << error;
    vk::Rgba8Image expected = app::renderLogLogPlot(plot);
    EXPECT_EQ(image.width, expected.width);
    EXPECT_EQ(image.height, expected.height);
    EXPECT_TRUE(image.texels == expected.texels) << file;
  }
}

// The sweep's rendering rows: what a CPU device can time in a sweep's minutes, and a GPU's sizes.
TEST(Cli, BenchSweepRendersUpToAMillionStrandsOnAGpu) {
  EXPECT_EQ(app::sweepRenderingStrandCounts(true, true), (std::vector<uint32_t>{1000}));
  EXPECT_EQ(app::sweepRenderingStrandCounts(true, false), (std::vector<uint32_t>{1000}));
  EXPECT_EQ(app::sweepRenderingStrandCounts(false, true), (std::vector<uint32_t>{1000, 10000}));
  EXPECT_EQ(app::sweepRenderingStrandCounts(false, false), (std::vector<uint32_t>{1000, 10000, 100000, 1000000}));
}

// The reports name the host's CPU (on lavapipe, the device itself): /proc/cpuinfo's first model
// name, with the family and model numbers that a virtual machine's bare name hides.
TEST(Host, CpuNameIsTheFirstModelNameWithItsFamilyAndModel) {
  const char* kvm = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 1\n"
                    "model name\t: AMD EPYC\nstepping\t: 2\n\nprocessor\t: 1\ncpu family\t: 25\nmodel\t\t: 17\n"
                    "model name\t: AMD EPYC 9654\n";
  EXPECT_EQ(app::cpuNameFromCpuinfo(kvm), "AMD EPYC (family 23, model 1)");
  EXPECT_EQ(app::cpuNameFromCpuinfo("model name : Some CPU @ 3.0GHz  \r\n"), "Some CPU @ 3.0GHz");
  // arm64 names no model; neither does an empty or unreadable file.
  EXPECT_EQ(app::cpuNameFromCpuinfo("processor\t: 0\nBogoMIPS\t: 50.00\nCPU implementer\t: 0x41\nCPU part\t: 0xd0c\n"),
            "unknown");
  EXPECT_EQ(app::cpuNameFromCpuinfo(""), "unknown");
  EXPECT_EQ(app::cpuNameFromCpuinfo("model name\t:\n"), "unknown");
}

TEST(Cli, ViewPresentsFramesInARealWindowWithoutValidationMessages) {
  CommandResult result =
      runStrandsUnderXvfb("view --validate --diagnostics --frames 12 --strands 400 --width 320 --height 240");
  if (result.status == -1) GTEST_SKIP() << "xvfb-run is not installed (third_party/install-deps.sh installs it)";
  EXPECT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("presented 12 frames"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("validation: no messages"), std::string::npos) << result.output;
}

} // namespace

namespace {

using namespace test;

// `strands study --quick` (the CI grid): every output is there and the numbers behave: the
// pendulum's error shrinks with substeps for every solver family, nothing is NaN, and the plots
// are real PNGs of the plot size.
// The fields of one line of RFC 4180 CSV (no line breaks inside fields).
std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') fields.back() += line[++i];
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) fields.emplace_back();
    else fields.back() += c;
  }
  return fields;
}

TEST(Study, QuickGridWritesConsistentReports) {
  std::string dir = std::string(STRANDS_TEST_OUTPUT_DIR) + "/study";
  CommandResult result = runStrands("study --quick --validate --out '" + dir + "'");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("[105/105]"), std::string::npos) << "a progress line per run";
  std::ifstream file(dir + "/study.json");
  nlohmann::json study = nlohmann::json::parse(file);
  EXPECT_FALSE(study["device"].get<std::string>().empty());
  EXPECT_EQ(study["host"], app::hostJson(app::thisHost()));
  ASSERT_EQ(study["runs"].size(), 105u);
  std::map<std::string, std::map<uint32_t, double>> pendulum; // family -> substeps -> E_pos
  for (const auto& run : study["runs"]) {
    EXPECT_EQ(run["nan_count"], 0) << run.dump();
    EXPECT_GT(run["gpu_ms_median"].get<double>(), 0.0) << run.dump();
    if (run["scene"] == "pendulum" && run["family"].get<std::string>().find("iterations") == std::string::npos)
      pendulum[run["family"]][run["substeps"]] = run["position_error"].get<double>();
  }
  for (const auto& [family, errors] : pendulum) {
    EXPECT_LT(errors.at(16), 0.5 * errors.at(4)) << family;
    EXPECT_LT(errors.at(4), 0.5 * errors.at(1)) << family;
  }
  // A header and a row per run, each with the header's fields (RFC 4180 quoting: the iterations
  // family's name holds a comma), the family's field as the JSON has it.
  std::ifstream csv(dir + "/study.csv");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);)
    rows.push_back(splitCsvLine(line));
  ASSERT_EQ(rows.size(), 106u);
  size_t familyColumn = std::find(rows[0].begin(), rows[0].end(), "family") - rows[0].begin();
  ASSERT_LT(familyColumn, rows[0].size());
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), rows[0].size()) << "row " << i;
    EXPECT_EQ(rows[i][familyColumn], study["runs"][i - 1]["family"].get<std::string>()) << "row " << i;
  }
  for (const char* plot : {"pendulum_gpu_ms.png", "chain_drop_projections.png", "driven_root_gpu_ms.png"}) {
    vk::Rgba8Image image;
    std::string error;
    ASSERT_TRUE(vk::readPng(dir + "/" + plot, image, error)) << error;
    EXPECT_EQ(image.width, 960u);
    EXPECT_EQ(image.height, 640u);
  }
  std::ifstream markdown(dir + "/study.md");
  std::string text((std::istreambuf_iterator<char>(markdown)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("## hanging_rest"), std::string::npos);
  EXPECT_NE(text.find("Cheapest under the tolerance"), std::string::npos);
}

} // namespace
