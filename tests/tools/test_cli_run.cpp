// e2egs run as a user runs it: bad input, reproducibility, and the end-to-end regression on a short
// simulated tiny room (thresholds set from measured values with a margin; README lists them).

#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"
#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/gaussian_ply.hpp"
#include "host/io/image_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

namespace e2egs::testing {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A short tiny-room dataset, simulated once per test process.
const fs::path& tiny_dataset() {
  static TempDir dir;
  static const fs::path data = [] {
    const fs::path out = dir / "tiny";
    const CliResult r = run_cli(std::string("simulate --scene ") + E2EGS_SOURCE_DIR +
                                "/assets/scenes/tiny_room.toml --set duration=0.45 --quiet --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out;
  }();
  return data;
}

// A schedule small enough for a reproducibility check, not for accuracy.
const char* kQuick =
    " --preset tiny --quiet --set init.iterations=12 --set tracking.iterations=4 --set mapping.iterations=6"
    " --set mapping.final_iterations=6 --set densify.every=5 --set densify.until=6 --set init.motion_evaluations=40";

TEST(CliRun, RejectsBadInputWithOneLine) {
  TempDir dir;
  const fs::path data = tiny_dataset();
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"--data " + (dir / "missing").string() + " --out " + (dir / "o1").string(), "missing"},
      {"--data " + data.string() + " --out " + (dir / "o2").string() + " --preset huge", "huge"},
      {"--data " + data.string() + " --out " + (dir / "o3").string() + " --set init.nope=1", "init.nope"},
      {"--data " + data.string() + " --out " + (dir / "o4").string() + " --set init.r_edge=2", "init.r_edge"},
      {"--data " + data.string() + " --out " + (dir / "o5").string() + " --calib " + (dir / "none.txt").string(),
       "none.txt"},
      {"--data " + data.string(), "--out"},
      // CLI11 alone would wrap a negative seed to 2^64 - 1 and run.
      {"--data " + data.string() + " --out " + (dir / "o9").string() + " --seed -1",
       "--seed: '-1' is not a whole number"},
      // A factor of 1 or less would call every run's noise an explosion.
      {"--data " + data.string() + " --out " + (dir / "o8").string() + " --set run.divergence_factor=0.5",
       "'run.divergence_factor' (0.5) must be 0 (off) or > 1"},
      // A value that does not fit the data stops the run before its output folder is made.
      {"--data " + data.string() + " --out " + (dir / "o10").string() + " --set edges.patch_size=121",
       "'edges.patch_size' (121) exceeds the 160x120 sensor"},
      {"--data " + data.string() + " --out " + (dir / "o11").string() + " --t0 0.3 --t1 0.1",
       "--t1 (0.1) must be greater than --t0 (0.3)"},
      {"--data " + data.string() + " --out " + (dir / "o12").string() + " --t0 5", "fewer than two events in [5, inf) s"},
      {"--data " + data.string() + " --out " + (dir / "o13").string() + " --width 160", "--width requires --height"},
      // Hundreds of millions of empty chunks would each be warned about and tracked.
      {"--data " + data.string() + " --out " + (dir / "o14").string() + " --set chunk.duration=1e-9",
       "'chunk.duration' (1e-09 s) splits the"},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli("run " + c.args);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_TRUE(has(r.output, c.expect)) << c.args << ": " << r.output;
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.args << ": " << r.output;
  }
  for (const char* out : {"o10", "o11", "o12", "o13", "o14"}) EXPECT_FALSE(fs::exists(dir / out)) << out;
  // An event file without events is named, not its folder.
  dir.write("no_events/events.txt", "");
  fs::create_symlink(data / "calib.txt", dir / "no_events/calib.txt");
  const CliResult empty = run_cli("run --data " + (dir / "no_events").string() + " --width 160 --height 120 --out " +
                                  (dir / "o7").string() + kQuick);
  EXPECT_NE(empty.exit_code, 0);
  EXPECT_TRUE(has(empty.output, (dir / "no_events/events.txt").string() + ": fewer than two events")) << empty.output;
  EXPECT_FALSE(fs::exists(dir / "o7/trajectory.txt"));
  // Malformed frame and depth lists beside the events fail before the run, naming file and line.
  for (const char* list : {"images.txt", "depth.txt"}) {
    const fs::path copy = dir / (std::string("with_bad_") + list);
    fs::create_directories(copy);
    for (const char* file : {"events.txt", "calib.txt", "groundtruth.txt", "images.txt", "frames", "depth.txt", "depth"})
      if (file != std::string(list)) fs::create_symlink(data / file, copy / file);
    const bool frames = list == std::string("images.txt");
    dir.write(copy.filename().string() + "/" + list,
              frames ? "0.0 frames/frame_000000.png\n0.05\n" : "0.0 depth/depth_000000.exr\n0.05\n");
    const CliResult r = run_cli("run --data " + copy.string() + " --out " + (dir / "o6").string() + kQuick);
    EXPECT_NE(r.exit_code, 0) << list;
    EXPECT_TRUE(has(r.output, std::string(list) + ":2")) << r.output;
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(fs::exists(dir / "o6/trajectory.txt")) << list;
  }
  // An existing, non-empty output folder is not overwritten without --force.
  dir.write("taken/keep.txt", "mine");
  const CliResult taken = run_cli("run --data " + data.string() + " --out " + (dir / "taken").string() + kQuick);
  EXPECT_NE(taken.exit_code, 0);
  EXPECT_TRUE(has(taken.output, "--force")) << taken.output;
  EXPECT_EQ(read_text(dir / "taken/keep.txt"), "mine");
}

// Ctrl-C, and SIGTERM as a batch system sends it at a time limit.
class CliRunSignal : public ::testing::TestWithParam<std::pair<const char*, int>> {};

TEST_P(CliRunSignal, SavesTheStateReached) {
  const auto [signal, exit_code] = GetParam();
  TempDir dir;
  const fs::path data = tiny_dataset();
  const fs::path out = dir / "run", console = dir / "console.txt";
  // A background job of a non-interactive shell starts with SIGINT ignored; the command installs its
  // handler before the first stage, so the signal is sent once a progress line (with its ETA) shows.
  // 5000 initialisation iterations keep the run inside that stage for minutes.
  const std::string command = std::string(E2EGS_BINARY) + " run --data " + data.string() + " --out " + out.string() +
                              " --preset tiny --set init.iterations=5000 > " + console.string() +
                              " 2>&1 & pid=$!; for i in $(seq 1200); do grep -q 'ETA' " + console.string() +
                              " && break; sleep 0.1; done; kill -" + signal + " $pid; wait $pid; echo rc=$?; cat " +
                              console.string();
  const CliResult r = run_shell(command);
  EXPECT_TRUE(has(r.output, fmt::format("rc={}", exit_code))) << r.output;
  EXPECT_TRUE(has(r.output, "interrupted; the state reached is saved in " + out.string())) << r.output;
  // What was reached is written whole: the knots so far, the Gaussians, the config and the log.
  const host::Trajectory trajectory = host::read_tum(out / "trajectory.txt");
  EXPECT_GE(trajectory.size(), 2u);
  for (const auto& pose : trajectory.poses()) EXPECT_TRUE(pose.T_world_camera.matrix().allFinite());
  const std::vector<shared::GaussianParams> gaussians = host::read_gaussian_ply(out / "gaussians.ply");
  EXPECT_GT(gaussians.size(), 0u);
  EXPECT_TRUE(fs::exists(out / "config.toml"));
  EXPECT_TRUE(has(read_text(out / "log.txt"), "interrupted after")) << read_text(out / "log.txt");
  EXPECT_FALSE(fs::exists(out / "metrics.json"));  // no evaluation of a run that did not finish
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_FALSE(has(entry.path().filename().string(), ".tmp-")) << entry.path();
}

INSTANTIATE_TEST_SUITE_P(CtrlCAndSigterm, CliRunSignal,
                         ::testing::Values(std::pair{"INT", 130}, std::pair{"TERM", 143}),
                         [](const ::testing::TestParamInfo<CliRunSignal::ParamType>& test) {
                           return std::string("SIG") + test.param.first;
                         });

// After a run stopped for divergence in `stage`: what is written whole is the state before that
// stage, finite knots and Gaussians of ordinary colours, and nothing is evaluated.
void expect_state_before_the_stage(const fs::path& out, const std::string& stage) {
  const host::Trajectory trajectory = host::read_tum(out / "trajectory.txt");
  EXPECT_GE(trajectory.size(), 2u);
  for (const auto& pose : trajectory.poses()) EXPECT_TRUE(pose.T_world_camera.matrix().allFinite());
  const std::vector<shared::GaussianParams> gaussians = host::read_gaussian_ply(out / "gaussians.ply");
  EXPECT_GT(gaussians.size(), 0u);
  for (const auto& g : gaussians) {
    EXPECT_TRUE(std::isfinite(g.mean_x) && std::isfinite(g.mean_y) && std::isfinite(g.mean_z));
    EXPECT_LT(std::fabs(g.f_dc), 1e6f);
  }
  EXPECT_TRUE(has(read_text(out / "log.txt"), "diverged: " + stage + " stage")) << read_text(out / "log.txt");
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_FALSE(has(entry.path().filename().string(), ".tmp-")) << entry.path();
}

TEST(CliRun, ANonFiniteLossNamesTheStageAndKeepsTheStateBeforeIt) {
  TempDir dir;
  const fs::path data = tiny_dataset(), out = dir / "run";
  // run.inject_nan_at puts a NaN into the initialisation's last knot before the run's 5th iteration.
  const CliResult r = run_cli("run --data " + data.string() + " --out " + out.string() + kQuick +
                              " --set run.inject_nan_at=5");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_TRUE(has(r.output, "init stage, chunk 1 of 9, iteration 5 of 12: the loss or a gradient is not finite"))
      << r.output;
  expect_state_before_the_stage(out, "init");  // the motion sweep's knots and the initial Gaussians
}

TEST(CliRun, AnExplodingLossNamesTheStageAndKeepsTheStateBeforeIt) {
  TempDir dir;
  const fs::path data = tiny_dataset(), out = dir / "run";
  // run.inject_explosion_at blows the Gaussians' intensities up before the run's 11th iteration:
  // every value stays finite, but the loss grows by hundreds of times.
  const CliResult r = run_cli("run --data " + data.string() + " --out " + out.string() + kQuick +
                              " --set run.inject_explosion_at=11");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_TRUE(has(r.output, "init stage, chunk 1 of 9, iteration 11 of 12: the loss ")) << r.output;
  EXPECT_TRUE(has(r.output, "times the median of the run's last 10")) << r.output;
  expect_state_before_the_stage(out, "init");  // not the blown-up Gaussians
}

// 10^8 Gaussians of 48 bytes exceed every Vulkan device's storage-buffer range (at most 2^32 - 1
// bytes): the error says which of the run's figures size the buffers, and no output folder is left
// for the next attempt to need --force for.
TEST(CliRun, AModelLargerThanTheDeviceFailsBeforeItsOutputFolder) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "o").string() +
                              " --preset tiny --quiet --set mapping.max_gaussians=100000000");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "more than the device's storage-buffer range")) << r.output;
  EXPECT_TRUE(has(r.output, "up to 100000000 Gaussians, the largest of densify.max_gaussians, mapping.max_gaussians"))
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

// Without a Vulkan driver the run fails before its output folder exists (it used to leave one
// with an empty log.txt, which the next attempt then needed --force for).
TEST(CliRun, NoVulkanDriverFailsBeforeItsOutputFolder) {
  TempDir dir;
  const std::string none = (dir / "none.json").string();
  // Both names of the loader's driver list (VK_DRIVER_FILES takes precedence where it is known).
  const CliResult r = run_shell("env -u VK_ADD_DRIVER_FILES VK_DRIVER_FILES=" + none + " VK_ICD_FILENAMES=" + none + " " +
                                E2EGS_BINARY + " run --data " + tiny_dataset().string() + " --out " +
                                (dir / "o").string() + " --preset tiny --quiet");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "e2egs: error: no Vulkan 1.2 driver found")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(CliRun, AChunkWithoutEventsIsSkippedAndItsPoseContinuesAtConstantVelocity) {
  TempDir dir;
  const fs::path data = tiny_dataset(), gap = dir / "gap";
  fs::create_directories(gap);
  for (const char* file : {"calib.txt", "groundtruth.txt", "images.txt", "frames", "depth.txt", "depth"})
    fs::create_symlink(data / file, gap / file);
  // Chunks are 0.05 s from the first event on; the sixth of nine loses all its events.
  std::istringstream in(read_text(data / "events.txt"));
  std::ostringstream kept;
  std::string line;
  double first = -1.0;
  while (std::getline(in, line)) {
    const double t = std::stod(line);
    if (first < 0) first = t;
    if (t < first + 0.2499 || t >= first + 0.3001) kept << line << '\n';
  }
  dir.write("gap/events.txt", kept.str());
  const CliResult r = run_cli("run --data " + gap.string() + " --out " + (dir / "run").string() + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "chunk 6 of 9 ([")) << r.output;
  EXPECT_TRUE(has(r.output, "has no events: its pose continues at constant velocity")) << r.output;
  // The path goes on through the gap: every knot is there, and the empty chunk's step is about its
  // neighbour's, not a stop.
  const host::Trajectory trajectory = host::read_tum(dir / "run/trajectory.txt");
  ASSERT_EQ(trajectory.size(), 10u);
  const auto& poses = trajectory.poses();
  for (const auto& pose : poses) EXPECT_TRUE(pose.T_world_camera.matrix().allFinite());
  const auto step = [&](size_t k) {
    return (poses[k + 1].T_world_camera.translation() - poses[k].T_world_camera.translation()).norm();
  };
  EXPECT_GT(step(5), 0.5 * step(4));
  EXPECT_LT(step(5), 2.0 * step(4));
  EXPECT_TRUE(fs::exists(dir / "run/metrics.json"));
}

// --t0 / --t1 take a part of a recording (a whole TUM-VIE sequence holds more events than a run
// wants): the knots, the evaluation and the renders stay inside it.
TEST(CliRun, TimeWindowReconstructsOnlyItsEvents) {
  TempDir dir;
  const CliResult r =
      run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + " --t0 0.1 --t1 0.3" + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const host::Trajectory trajectory = host::read_tum(dir / "run/trajectory.txt");
  EXPECT_EQ(trajectory.size(), 5u);  // four chunks of 0.05 s
  EXPECT_GE(trajectory.start_time(), 0.1);
  EXPECT_LT(trajectory.end_time(), 0.3);
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  EXPECT_EQ(m["ate"]["se3"]["matched"], 5);
  EXPECT_LT(m["ate"]["se3"]["matched_groundtruth_length"].get<double>(), 0.2);  // the whole room's is 0.38 m
  std::istringstream renders(read_text(dir / "run/renders/images.txt"));
  size_t rendered = 0;
  for (std::string line; std::getline(renders, line);) {
    if (line.empty() || line[0] == '#') continue;
    const double t = std::stod(line);
    EXPECT_GE(t, trajectory.start_time()) << line;
    EXPECT_LE(t, trajectory.end_time()) << line;
    ++rendered;
  }
  EXPECT_EQ(rendered, 3u);  // the frames at 0.15, 0.2 and 0.25 s
  EXPECT_TRUE(has(read_text(dir / "run/log.txt"), "events in [0.1")) << read_text(dir / "run/log.txt");
}

// The progress lines' ETA is unknown until a second iteration has run (the first also builds the
// pipelines, and follows the motion sweep), then counts down to 0.
TEST(CliRun, ProgressShowsAnEtaOnceTheIterationTimeIsKnown) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::string> lines;
  std::istringstream log(read_text(dir / "run/log.txt"));
  for (std::string line; std::getline(log, line);)
    if (has(line, " ETA ")) lines.push_back(line);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_TRUE(has(lines.front(), "it     1/") && has(lines.front(), "ETA --")) << lines.front();
  for (size_t i = 1; i < lines.size(); ++i)
    EXPECT_TRUE(std::regex_search(lines[i], std::regex("ETA [0-9]+ s$"))) << lines[i];
  EXPECT_TRUE(has(lines.back(), "ETA 0 s")) << lines.back();
}

// --profile times the stages' passes (to stderr and log.txt; stdout keeps metrics.json) and leaves
// the run as it was.
TEST(CliRun, ProfileTimesTheStagesPassesAndChangesNothing) {
  TempDir dir;
  const std::string run = "run --data " + tiny_dataset().string() + kQuick + " --set loss.alpha_threshold=0";
  const CliResult plain = run_cli(run + " --out " + (dir / "plain").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const CliResult profiled = run_cli(run + " --out " + (dir / "profiled").string() + " --profile");
  ASSERT_EQ(profiled.exit_code, 0) << profiled.output;
  EXPECT_FALSE(has(plain.output, "GPU pass")) << plain.output;
  const std::string log = read_text(dir / "profiled/log.txt");
  for (const std::string& text : {profiled.output, log}) {
    EXPECT_TRUE(has(text, "GPU time of the stages' iterations")) << text;
    for (const char* pass : {"accumulate", "edges/raw", "splat rasterize", "splat backward", "loss forward", "adam"})
      EXPECT_TRUE(std::regex_search(text, std::regex(std::string(pass) + " +[1-9][0-9]* +[0-9.]+ +[0-9.]+"))) << pass;
  }
  EXPECT_EQ(read_text(dir / "plain/trajectory.txt"), read_text(dir / "profiled/trajectory.txt"));
  EXPECT_EQ(read_text(dir / "plain/gaussians.ply"), read_text(dir / "profiled/gaussians.ply"));
}

TEST(CliRun, AStageWhoseMaskKeepsNoPixelSaysSo) {
  TempDir dir;
  // Twelve initialisation iterations leave the map's alpha below loss.alpha_threshold everywhere.
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "tracking stage, chunk 4 of 9: no pixel passed the loss's mask in 4 iterations"))
      << r.output;
  // With the mask off every tracking stage compares pixels.
  const CliResult all = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "all").string() + kQuick +
                                " --set loss.alpha_threshold=0");
  ASSERT_EQ(all.exit_code, 0) << all.output;
  EXPECT_FALSE(has(all.output, "tracking stage")) << all.output;
}

TEST(CliRun, SameSeedSameDeviceGivesTheSameResultAndEvalReadsItAsTheRunDid) {
  TempDir dir;
  const fs::path data = tiny_dataset();
  for (const char* name : {"a", "b"}) {
    const CliResult r = run_cli("run --data " + data.string() + " --out " + (dir / name).string() + kQuick + " --seed 3");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(read_text(dir / "a/trajectory.txt"), read_text(dir / "b/trajectory.txt"));
  EXPECT_EQ(read_text(dir / "a/gaussians.ply"), read_text(dir / "b/gaussians.ply"));
  // The re-tracking diagnostic runs after the final stage and puts the run's own knots back.
  const CliResult c = run_cli("run --data " + data.string() + " --out " + (dir / "c").string() + kQuick +
                              " --seed 3 --set tracking.retrack_final=true");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_EQ(read_text(dir / "a/trajectory.txt"), read_text(dir / "c/trajectory.txt"));
  EXPECT_EQ(read_text(dir / "a/gaussians.ply"), read_text(dir / "c/gaussians.ply"));
  EXPECT_TRUE(nlohmann::json::parse(read_text(dir / "c/metrics.json"))["tracking_oracle"].contains("retrack"));

  // `e2egs eval` on the written trajectory reads the same ATE summary, under the same keys, as
  // metrics.json (eval adds the alignment and per-pose errors around it). trajectory.txt carries 9
  // digits, hence the tolerance.
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "a/metrics.json"));
  for (const char* align : {"se3", "sim3"}) {
    SCOPED_TRACE(align);
    const fs::path json = dir / (std::string(align) + ".json");
    const CliResult e = run_cli("eval --align " + std::string(align) + " --max-dt 0.01 --est " +
                                (dir / "a/trajectory.txt").string() + " --gt " + (data / "groundtruth.txt").string() +
                                " --json " + json.string());
    ASSERT_EQ(e.exit_code, 0) << e.output;
    const nlohmann::json run = m["ate"][align], eval = nlohmann::json::parse(read_text(json))["trajectory"];
    ASSERT_TRUE(run.contains("rmse")) << run.dump();
    for (const auto& [key, value] : run.items()) {
      ASSERT_TRUE(eval.contains(key)) << key;
      if (value.is_number_float()) EXPECT_NEAR(eval[key].get<double>(), value.get<double>(), 1e-6) << key;
      else EXPECT_EQ(eval[key], value) << key;
    }
  }

  // `e2egs eval --runs` reads the run folders' figures under the keys run writes them with.
  const fs::path runs_json = dir / "runs.json";
  const CliResult summary = run_cli("eval --runs " + (dir / "a").string() + " " + (dir / "b").string() + " --json " +
                                    runs_json.string());
  ASSERT_EQ(summary.exit_code, 0) << summary.output;
  EXPECT_TRUE(has(summary.output, "median")) << summary.output;
  const nlohmann::json j = nlohmann::json::parse(read_text(runs_json));
  ASSERT_EQ(j["runs"].size(), 2u);
  for (const auto& [key, value] : j["runs"][0]["figures"].items()) {
    SCOPED_TRACE(key);
    nlohmann::json expected = m;
    for (size_t start = 0, dot = 0; dot != std::string::npos; start = dot + 1) {
      dot = key.find('.', start);
      expected = expected.at(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    }
    ASSERT_TRUE(value.is_number()) << value.dump();
    EXPECT_EQ(value.get<double>(), expected.get<double>());
    EXPECT_EQ(j["summary"][key]["count"], 2);
    // Two runs alike to the bit: every statistic is the run's figure (the wall time aside).
    if (key != "wall_seconds") {
      EXPECT_EQ(j["summary"][key]["median"].get<double>(), expected.get<double>());
    }
  }
  EXPECT_EQ(j["runs"][1]["seed"], 3);
  EXPECT_EQ(j["runs"][1]["status"], "complete");
}

// The tiny dataset as another layout would hold it: its events, a TUM-VIE calibration JSON (pinhole,
// camera 2 = the left event camera; the image size comes from it) and the ground truth as Replica's
// traj.txt (row-major 4x4 camera-to-world a line) with poses_ts.txt.
fs::path replica_layout_copy(TempDir& dir) {
  const fs::path data = tiny_dataset(), out = dir / "layout";
  fs::create_directories(out);
  fs::copy_file(data / "events.txt", out / "events.txt");
  std::ofstream traj(out / "traj.txt"), times(out / "poses_ts.txt");
  std::istringstream gt(read_text(data / "groundtruth.txt"));
  for (std::string line; std::getline(gt, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    double t, x, y, z, qx, qy, qz, qw;
    f >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
    const Eigen::Matrix3d R = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    const double row[16] = {R(0, 0), R(0, 1), R(0, 2), x, R(1, 0), R(1, 1), R(1, 2), y,
                            R(2, 0), R(2, 1), R(2, 2), z, 0, 0, 0, 1};
    for (int k = 0; k < 16; ++k) traj << (k ? " " : "") << fmt::format("{:.9g}", row[k]);
    traj << "\n";
    times << fmt::format("{:.9f}\n", t);
  }
  std::string cameras;
  for (int i = 0; i < 4; ++i)
    cameras += std::string(i ? ", " : "") +
               "{\"camera_type\": \"pinhole\", \"intrinsics\": {\"fx\": 130, \"fy\": 130, \"cx\": 79.5, \"cy\": 59.5}}";
  dir.write("layout/calibration.json",
            "{\"value0\": {\"T_imu_cam\": [{\"px\": 0, \"py\": 0, \"pz\": 0, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}, "
            "{\"px\": 0, \"py\": 0, \"pz\": 0, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}, "
            "{\"px\": 0, \"py\": 0, \"pz\": 0, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}, "
            "{\"px\": 0, \"py\": 0, \"pz\": 0, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}], "
            "\"intrinsics\": [" + cameras + "], \"resolution\": [[160, 120], [160, 120], [160, 120], [160, 120]]}}\n");
  return out;
}

TEST(CliRun, ReadsATumVieCalibrationAndReplicaGroundTruth) {
  TempDir dir;
  const fs::path data = replica_layout_copy(dir);
  const std::string calib = " --calib " + (data / "calibration.json").string();
  const CliResult r = run_cli("run --data " + data.string() + " --out " + (dir / "run").string() + calib + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  EXPECT_GE(m["ate"]["se3"]["matched"].get<int>(), 5);  // traj.txt found beside the events and read
  // The same ground truth through the TUM-VIE mocap path (IMU = camera here, microseconds).
  {
    std::ofstream mocap(data / "mocap.txt");
    std::istringstream gt(read_text(tiny_dataset() / "groundtruth.txt"));
    for (std::string line; std::getline(gt, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream f(line);
      double t;
      f >> t;
      std::string rest;
      std::getline(f, rest);
      mocap << fmt::format("{:.0f}", t * 1e6) << rest << "\n";
    }
  }
  const CliResult mocap = run_cli("run --data " + data.string() + " --out " + (dir / "mocap").string() + calib +
                                  " --groundtruth " + (data / "mocap.txt").string() +
                                  " --groundtruth-format tumvie-mocap" + kQuick);
  ASSERT_EQ(mocap.exit_code, 0) << mocap.output;
  const nlohmann::json mm = nlohmann::json::parse(read_text(dir / "mocap/metrics.json"));
  EXPECT_EQ(mm["ate"]["se3"]["matched"], m["ate"]["se3"]["matched"]);
  EXPECT_NEAR(mm["ate"]["se3"]["rmse"].get<double>(), m["ate"]["se3"]["rmse"].get<double>(), 1e-6);

  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {calib + " --width 100 --height 100", "calibration.json"},
      {" --groundtruth-format tumvie-mocap --groundtruth " + (data / "traj.txt").string() + " --calib " +
           (tiny_dataset() / "calib.txt").string() + " --width 160 --height 120",
       "calibration JSON"},
      {calib + " --groundtruth-format bogus", "groundtruth-format"},
      {calib + " --groundtruth " + (dir / "nothing.txt").string(), "nothing.txt"},
  };
  for (const Case& c : cases) {
    const CliResult bad = run_cli("run --data " + data.string() + " --out " + (dir / "bad").string() + c.args + kQuick);
    EXPECT_NE(bad.exit_code, 0) << c.args;
    EXPECT_TRUE(has(bad.output, c.expect)) << c.args << ": " << bad.output;
  }
  fs::remove(data / "poses_ts.txt");
  const CliResult no_times = run_cli("run --data " + data.string() + " --out " + (dir / "bad2").string() + calib + kQuick);
  EXPECT_NE(no_times.exit_code, 0);
  EXPECT_TRUE(has(no_times.output, "poses_ts.txt")) << no_times.output;
}

// init.constant_velocity: the initial knots move as one twist, knot k = Exp(k xi) T_0 for chunks
// of equal length, so every initial knot-to-knot motion is the same (and not the identity the
// knots start from). Mapping is off so that nothing moves the initial knots afterwards.
TEST(CliRun, ConstantVelocityInitialisationMovesTheKnotsAsOneTwist) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set init.constant_velocity=true --set mapping.iterations=0"
                              " --set init.motion=identity --set lr.pose=1e-3 --set lr.init_pose_scale=1"
                              " --set mapping.final_iterations=0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const host::Trajectory trajectory = host::read_tum(dir / "run/trajectory.txt");
  ASSERT_GE(trajectory.size(), 4u);  // knot 0 and the three initial chunks' knots
  auto world_to_camera = [&](size_t k) { return trajectory[k].T_world_camera.inverse(Eigen::Isometry); };
  auto step = [&](size_t k) { return world_to_camera(k) * world_to_camera(k - 1).inverse(Eigen::Isometry); };
  const host::Vector6d first = host::se3_log(step(1));
  EXPECT_GT(first.norm(), 1e-5) << "the shared velocity never moved";
  for (size_t k = 2; k <= 3; ++k) {
    // The file's 9 significant digits bound the agreement.
    EXPECT_LT((host::se3_log(step(k)) - first).norm(), 1e-6 + 1e-4 * first.norm()) << "knot " << k;
  }
}

// mapping.max_gaussians keeps room for the bundle adjustments' new Gaussians that densification may
// not take; metrics.json lists each insertion. Densification here cannot grow at all (its cap is
// init.gaussians), so every Gaussian beyond 2000 is a new one.
TEST(CliRun, NewGaussiansGoIntoTheRoomMappingMaxGaussiansKeeps) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set densify.max_gaussians=2000 --set mapping.max_gaussians=2300"
                              " --set mapping.new_gaussians=120 --set mapping.new_depth_radius=6");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  ASSERT_TRUE(m.contains("insertions")) << m.dump(2);
  const nlohmann::json& insertions = m["insertions"];
  ASSERT_EQ(insertions.size(), 2u) << insertions.dump();  // before the bundle adjustments after chunks 5 and 8
  uint32_t added = 0;
  for (const auto& i : insertions) {
    EXPECT_GE(i["room"].get<uint32_t>(), 180u) << i.dump();  // 300 free at first, less what the first took
    EXPECT_GE(i["candidates"].get<uint32_t>(), i["added"].get<uint32_t>()) << i.dump();
    EXPECT_EQ(i["added"].get<uint32_t>(), std::min(120u, i["candidates"].get<uint32_t>())) << i.dump();
    added += i["added"].get<uint32_t>();
  }
  EXPECT_GT(added, 0u);
  EXPECT_LE(m["gaussians"].get<uint32_t>(), 2000u + added) << "densification grew past densify.max_gaussians";
  const std::string log = read_text(dir / "run/log.txt");
  EXPECT_NE(log.find("mapping.new_gaussians: " + std::to_string(added) + " added over 2 insertions\n"),
            std::string::npos) << log;
}

// The knots of a quick run with 6-chunk bundle adjustment windows and `sets` on top.
host::Trajectory knots_of_quick_run(const std::string& sets) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set mapping.window_chunks=6" + sets);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return host::read_tum(dir / "run/trajectory.txt");
}

double knot_moved(const host::StampedPose& a, const host::StampedPose& b) {
  return host::se3_log(a.T_world_camera.inverse(Eigen::Isometry) * b.T_world_camera).norm();
}

// mapping.held_knots: with 6-chunk windows the short room's bundle adjustments run after chunks 5
// and 8 over knots 0-6, then 3-9. Holding 4 keeps the initial knots 1-3 where the initialisation put
// them, which a run without bundle adjustment shows (the same seed: nothing before the first
// adjustment differs); without it the first adjustment moves them.
TEST(CliRun, HeldKnotsStayWhereTheEarlierStagesPutThem) {
  auto knots_of = [](const std::string& sets) { return knots_of_quick_run(" --set mapping.final_iterations=0" + sets); };
  const host::Trajectory unadjusted = knots_of(" --set mapping.iterations=0");
  const host::Trajectory held = knots_of(" --set mapping.held_knots=4");
  const host::Trajectory free = knots_of("");
  ASSERT_GE(unadjusted.size(), 10u);
  ASSERT_EQ(held.size(), unadjusted.size());
  ASSERT_EQ(free.size(), unadjusted.size());
  double free_moved = 0.0;
  for (size_t k = 1; k <= 3; ++k) {
    EXPECT_LT(knot_moved(held[k], unadjusted[k]), 1e-12) << "held knot " << k << " moved";
    free_moved = std::max(free_moved, knot_moved(free[k], unadjusted[k]));
  }
  EXPECT_GT(free_moved, 1e-6) << "without held knots the first adjustment moved no initial knot";
  // Knot 4 is free in the first adjustment and 7-9 in the second: the held run still adjusts.
  EXPECT_GT(knot_moved(held[9], unadjusted[9]), 1e-6);
}

// mapping.hold_initial_knots: the initial knots 1-3 stay where the initialisation put them through
// the local and the final bundle adjustments (a run without either shows where that is); the knots
// after them still move.
TEST(CliRun, HeldInitialKnotsStayThroughEveryAdjustment) {
  const host::Trajectory unadjusted =
      knots_of_quick_run(" --set mapping.iterations=0 --set mapping.final_iterations=0");
  const host::Trajectory held = knots_of_quick_run(" --set mapping.hold_initial_knots=true");
  ASSERT_GE(unadjusted.size(), 10u);
  ASSERT_EQ(held.size(), unadjusted.size());
  for (size_t k = 0; k <= 3; ++k)
    EXPECT_LT(knot_moved(held[k], unadjusted[k]), 1e-12) << "initial knot " << k << " moved";
  EXPECT_GT(knot_moved(held[4], unadjusted[4]), 1e-6) << "the first tracked knot did not move in any adjustment";
  const size_t last = held.size() - 1;
  EXPECT_GT(knot_moved(held[last], unadjusted[last]), 1e-6) << "the final adjustment moved nothing";
}

// tracking.window_chunks lets a tracking window start in the chunks before the new one (their knots
// held): with a cap above one chunk's events (~30k here), only the reaching windows get past it.
TEST(CliRun, TrackingWindowsReachBackOverTheHeldChunks) {
  std::map<uint32_t, uint64_t> longest;
  for (const uint32_t reach : {1u, 3u}) {
    TempDir dir;
    const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                                " --set tracking.events_max=90000 --set tracking.window_chunks=" + std::to_string(reach) +
                                " --set mapping.iterations=0 --set mapping.final_iterations=0");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
    for (const auto& s : m["stages"])
      if (s["stage"] == "tracking") longest[reach] = s["longest_window_events"].get<uint64_t>();
  }
  ASSERT_EQ(longest.size(), 2u);
  EXPECT_LT(longest[1], 45000u) << "a window inside one chunk";
  EXPECT_GT(longest[3], longest[1] + 15000u) << "no window reached back";
  EXPECT_LE(longest[3], 90000u);
}

// init.growing: the initialisation runs once per initial chunk (chunk 1, then 1-2, then 1-3), its
// iterations split evenly, and each new knot starts at constant velocity, not at the identity.
TEST(CliRun, GrowingInitialisationFitsOneMoreChunkPerPhase) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set init.growing=true --set mapping.iterations=0 --set mapping.final_iterations=0"
                              " --set init.motion=identity --set lr.pose=1e-3 --set lr.init_pose_scale=1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  const nlohmann::json& init = m["stages"][0];
  EXPECT_EQ(init["stage"], "init");
  EXPECT_EQ(init["runs"], 3);         // init.chunks of the tiny preset
  EXPECT_EQ(init["iterations"], 12);  // init.iterations of kQuick, 4 a phase
  const host::Trajectory trajectory = host::read_tum(dir / "run/trajectory.txt");
  ASSERT_GE(trajectory.size(), 4u);
  for (size_t k = 1; k <= 3; ++k)
    EXPECT_GT(host::se3_log(trajectory[k].T_world_camera).norm(), 1e-6) << "knot " << k << " never left the identity";
}

// init.groundtruth_depth (a diagnostic oracle): with nothing optimised, every Gaussian written sits
// at the simulator's depth of the first view under its pixel.
TEST(CliRun, GroundTruthDepthPlacesTheInitialGaussians) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() +
                              " --preset tiny --quiet --set init.groundtruth_depth=true --set init.iterations=0"
                              " --set tracking.iterations=0 --set mapping.iterations=0 --set mapping.final_iterations=0"
                              " --set mapping.new_gaussians=0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "groundtruth_depth")) << r.output;  // no warning
  const host::Image depth = host::read_image(tiny_dataset() / "depth/depth_000000.exr");
  const auto gaussians = host::read_gaussian_ply(dir / "run/gaussians.ply");
  const double fx = 130.0, fy = 130.0, cx = 79.5, cy = 59.5;  // assets/scenes/tiny_room.toml
  size_t checked = 0;
  for (const auto& g : gaussians) {
    const double u = fx * g.mean_x / g.mean_z + cx, v = fy * g.mean_y / g.mean_z + cy;
    if (!(g.mean_z > 0 && u >= 0 && v >= 0 && u < depth.size.width - 1 && v < depth.size.height - 1)) continue;
    const double d = depth.pixels[size_t(std::lround(v)) * depth.size.width + size_t(std::lround(u))];
    // A Gaussian on a pixel boundary may round to its neighbour: compare with the pixels around it.
    double best = std::abs(double(g.mean_z) - d);
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int uu = int(std::lround(u)) + du, vv = int(std::lround(v)) + dv;
        if (uu >= 0 && vv >= 0 && uu < int(depth.size.width) && vv < int(depth.size.height))
          best = std::min(best, std::abs(double(g.mean_z) - depth.pixels[size_t(vv) * depth.size.width + size_t(uu)]));
      }
    EXPECT_LT(best, 1e-4 * d) << "Gaussian at " << u << ", " << v;
    ++checked;
  }
  EXPECT_GT(checked, gaussians.size() / 2);
}

// init.motion = "sweep": with nothing optimised, the initial knots are the sweep's constant
// velocity, and on the room that is the camera's motion (measured: 3.96 cm and 0.52 degrees a
// chunk against 4.22 cm and 0.51; direction cosine 0.91, rotation error 0.06-0.10 degrees).
TEST(CliRun, MotionSweepFindsTheFirstChunksMotion) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() +
                              " --preset tiny --quiet --set init.motion=sweep --set init.iterations=0"
                              " --set tracking.iterations=0 --set mapping.iterations=0 --set mapping.final_iterations=0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(read_text(dir / "run/log.txt"), "init.motion sweep:"));
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  EXPECT_GT(m["initial_motion"]["focus"].get<double>(), m["initial_motion"]["focus_without_motion"].get<double>());
  const host::Trajectory estimate = host::read_tum(dir / "run/trajectory.txt");
  const host::Trajectory truth = host::read_tum(tiny_dataset() / "groundtruth.txt");
  ASSERT_GE(estimate.size(), 4u);
  for (size_t k = 1; k <= 3; ++k) {
    const double t0 = estimate[k - 1].t, t1 = estimate[k].t;
    const Eigen::Isometry3d step = estimate[k - 1].T_world_camera.inverse(Eigen::Isometry) * estimate[k].T_world_camera;
    const Eigen::Isometry3d true_step = truth.pose_at(t0).inverse(Eigen::Isometry) * truth.pose_at(t1);
    const Eigen::Vector3d t = step.translation(), g = true_step.translation();
    EXPECT_GT(t.dot(g) / (t.norm() * g.norm()), 0.8) << "chunk " << k << ": " << t.transpose() << " against " << g.transpose();
    EXPECT_NEAR(t.norm() / g.norm(), 1.0, 0.25) << "chunk " << k;
    const double rotation_error = Eigen::AngleAxisd(true_step.linear().transpose() * step.linear()).angle() * 180 / M_PI;
    EXPECT_LT(rotation_error, 0.25) << "chunk " << k << ", degrees";
  }
}

// lr.init_pose_scale = 0: the initial knots keep the motion sweep's constant velocity through the
// initialisation (nothing later moves them with the bundle adjustments off); at 1 it moves them.
TEST(CliRun, InitPoseScaleZeroKeepsTheSweepsVelocity) {
  auto largest_step_change = [](const fs::path& out, const std::string& scale) {
    const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + out.string() + kQuick +
                                " --set mapping.iterations=0 --set mapping.final_iterations=0"
                                " --set lr.init_pose_scale=" + scale);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const host::Trajectory knots = host::read_tum(out / "trajectory.txt");
    EXPECT_GE(knots.size(), 4u);
    double largest = 0.0;
    Eigen::Isometry3d first_step = Eigen::Isometry3d::Identity();
    for (size_t k = 1; k <= 3 && k < knots.size(); ++k) {
      const Eigen::Isometry3d step = knots[k - 1].T_world_camera.inverse(Eigen::Isometry) * knots[k].T_world_camera;
      if (k == 1) first_step = step;
      largest = std::max(largest, (step.matrix() - first_step.matrix()).cwiseAbs().maxCoeff());
    }
    return largest;
  };
  TempDir dir;
  EXPECT_LT(largest_step_change(dir / "held", "0"), 1e-6);
  EXPECT_GT(largest_step_change(dir / "free", "1"), 1e-5);
}

// The map built at the truth (tracking.groundtruth_oracle), then a final bundle adjustment of 20
// iterations free to move the knots from the truth's (tracking.oracle_free_final); `extra` adds
// settings. Returns the largest distance of a written knot from the truth's (relative to the first).
double largest_knot_offset_after_a_free_final(const std::string& extra) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set mapping.final_iterations=20 --set tracking.groundtruth_oracle=true"
                              " --set tracking.oracle_free_final=true" + extra);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const host::Trajectory knots = host::read_tum(dir / "run/trajectory.txt");
  const host::Trajectory truth = host::read_tum(tiny_dataset() / "groundtruth.txt");
  EXPECT_GT(knots.size(), 5u);
  double largest = 0.0;
  for (size_t k = 1; k < knots.size(); ++k) {
    const Eigen::Isometry3d expected = truth.pose_at(knots[0].t).inverse(Eigen::Isometry) * truth.pose_at(knots[k].t);
    largest = std::max(largest, (knots[k].T_world_camera.translation() - expected.translation()).norm());
  }
  return largest;
}

// tracking.oracle_free_final: the final bundle adjustment moves the knots from the truth's, so the
// written knots leave the truth (a little, in this quick schedule) where without it they are the
// truth's to the digit.
TEST(CliRun, OracleFreeFinalMovesTheKnotsFromTheTruth) {
  const double largest = largest_knot_offset_after_a_free_final("");
  EXPECT_GT(largest, 1e-5) << "the final adjustment moved no knot";
  EXPECT_LT(largest, 0.02) << "20 steps at lr.pose 1e-4 move a knot by millimetres";
}

// lr.pose_epsilon reaches the bundle adjustment's knots: the same free final adjustment with an
// epsilon far above the gradients (0.1-30) steps each knot by lr |g| / eps ~ 3e-9 m, so 20 steps
// leave every knot at the truth to well under the micrometre, where Adam's own epsilon moves them
// by more than 1e-5 m (the test above). Measured: 1.4e-8 m, the written file's precision.
TEST(CliRun, PoseEpsilonSizesTheBundleAdjustmentsKnotSteps) {
  const double largest = largest_knot_offset_after_a_free_final(" --set lr.pose_epsilon=1e6");
  EXPECT_LT(largest, 1e-6) << "an epsilon of 1e6 should leave the knots at the truth; the largest moved " << largest;
}

// mapping.roll_sweep_degrees: before each local bundle adjustment a roll rate within the bracket is
// searched; metrics.json and the log say what each one found, a rate is only taken when it
// focuses the window's events better than the knots did, and a rate taken changes the path (the
// same run with the sweep off writes the same knots only when every rate found was 0).
TEST(CliRun, RollSweepSaysWhatEachWindowFoundWithinItsBracket) {
  TempDir dir;
  const std::string common = " --data " + tiny_dataset().string() + kQuick + " --set mapping.final_iterations=0";
  const CliResult r = run_cli("run --out " + (dir / "run").string() + common +
                              " --set mapping.roll_sweep_degrees=20 --set mapping.roll_sweep_evaluations=8");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CliResult off = run_cli("run --out " + (dir / "off").string() + common);
  ASSERT_EQ(off.exit_code, 0) << off.output;
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  ASSERT_TRUE(m.contains("roll_sweep")) << m.dump(1);
  // 0.45 s = 9 chunks, 3 initial, a bundle adjustment every 3 tracked ones.
  ASSERT_EQ(m["roll_sweep"].size(), 2u) << m["roll_sweep"].dump(1);
  bool any_rate = false;
  for (const auto& sweep : m["roll_sweep"]) {
    const double rate = sweep["rate_degrees_per_second"].get<double>();
    EXPECT_LE(std::abs(rate), 20.0) << sweep.dump();
    if (rate != 0.0) {
      EXPECT_GT(sweep["focus"].get<double>(), sweep["focus_before"].get<double>()) << sweep.dump();
    } else {
      EXPECT_EQ(sweep["focus"].get<double>(), sweep["focus_before"].get<double>()) << sweep.dump();
    }
    EXPECT_LT(sweep["t0"].get<double>(), sweep["t1"].get<double>());
    any_rate = any_rate || rate != 0.0;
  }
  EXPECT_NE(read_text(dir / "run/log.txt").find("mapping.roll_sweep_degrees:"), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(read_text(dir / "off/metrics.json")).contains("roll_sweep"));
  EXPECT_EQ(read_text(dir / "run/trajectory.txt") == read_text(dir / "off/trajectory.txt"), !any_rate);
}

// The tracking diagnostics on the short room: with the oracle every knot is the truth's (ATE ~0),
// each chunk's entry holds the true motion and the constant-velocity seed's error, both recomputed
// here from the written knots; re-tracking on the final map starts from the same truth knots, so
// its seeds are the same.
TEST(CliRun, TrackingOracleBuildsTheMapAtTheTruthAndScoresEachChunk) {
  TempDir dir;
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "run").string() + kQuick +
                              " --set tracking.groundtruth_oracle=true --set tracking.retrack_final=true");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "no ground truth")) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read_text(dir / "run/metrics.json"));
  // Not 0: the ATE pairs each knot with the nearest ground-truth stamp (200 Hz, within 2.5 ms at
  // 0.9 m/s); measured 9.4e-5 m.
  EXPECT_LT(m["ate"]["se3"]["rmse"].get<double>(), 5e-4);
  const host::Trajectory knots = host::read_tum(dir / "run/trajectory.txt");
  const host::Trajectory truth = host::read_tum(tiny_dataset() / "groundtruth.txt");
  const size_t init_chunks = 3;  // the tiny preset's
  ASSERT_GT(knots.size(), init_chunks + 2);
  const nlohmann::json& online = m["tracking_oracle"]["online"];
  const nlohmann::json& retrack = m["tracking_oracle"]["retrack"];
  ASSERT_EQ(online["chunks"].get<size_t>(), knots.size() - 1 - init_chunks) << online.dump();
  ASSERT_EQ(retrack["chunks"].get<size_t>(), knots.size() - 1 - init_chunks) << retrack.dump();

  auto world_to_camera = [&](size_t k) { return knots[k].T_world_camera.inverse(Eigen::Isometry); };
  auto entry_vector = [](const nlohmann::json& part) {
    host::Vector6d v;
    for (int a = 0; a < 3; ++a)
      v[a] = part["translation"][a].get<double>(), v[3 + a] = part["rotation_degrees"][a].get<double>() * M_PI / 180;
    return v;
  };
  bool tracking_moved = false;
  for (size_t i = 0; i < online["per_chunk"].size(); ++i) {
    const nlohmann::json& e = online["per_chunk"][i];
    const size_t chunk = e["chunk"].get<size_t>(), k = chunk + 1;
    SCOPED_TRACE(fmt::format("chunk {}", chunk));
    ASSERT_EQ(chunk, init_chunks + i);
    // The knot written is the truth's, relative to the first pose (trajectory.txt has 9 digits).
    const Eigen::Isometry3d expected = truth.pose_at(knots[0].t).inverse(Eigen::Isometry) * truth.pose_at(knots[k].t);
    EXPECT_LT((knots[k].T_world_camera.translation() - expected.translation()).norm(), 1e-6);
    EXPECT_LT((knots[k].T_world_camera.linear() - expected.linear()).norm(), 1e-6);
    const host::Vector6d motion = host::se3_log(world_to_camera(k) * world_to_camera(k - 1).inverse(Eigen::Isometry));
    const double ratio = (knots[k].t - knots[k - 1].t) / (knots[k - 1].t - knots[k - 2].t);
    const Eigen::Isometry3d seed =
        host::se3_exp(ratio * host::se3_log(world_to_camera(k - 1) * world_to_camera(k - 2).inverse(Eigen::Isometry))) *
        world_to_camera(k - 1);
    const host::Vector6d seed_error = host::se3_log(seed * world_to_camera(k).inverse(Eigen::Isometry));
    EXPECT_LT((entry_vector(e["true_motion"]) - motion).norm(), 1e-5);
    EXPECT_LT((entry_vector(e["seed"]) - seed_error).norm(), 1e-5);
    EXPECT_LT((entry_vector(retrack["per_chunk"][i]["seed"]) - entry_vector(e["seed"])).norm(), 1e-12);
    // On this smooth path the constant velocity of two true knots is within a few millimetres.
    EXPECT_LT(seed_error.head<3>().norm(), 0.01);
    const host::Vector6d tracked = entry_vector(e["tracked"]);
    ASSERT_TRUE(tracked.allFinite());
    EXPECT_LT(tracked.head<3>().norm(), 0.05);
    tracking_moved = tracking_moved || (tracked - seed_error).norm() > 1e-6;
  }
  EXPECT_TRUE(tracking_moved);
}

// init.event_depth with the oracle's knots (known before the initialisation): nothing optimised,
// the Gaussians the sweep moved sit nearer the simulator's depth than the prior's samples did,
// if not by much over the 0.15 s of the initial chunks (measured: median relative error 0.198
// against 0.233; docs/reconstruction-log.md: too coarse over three chunks to stand in for the depth oracle).
TEST(CliRun, EventDepthMovesTheInitialGaussiansTowardsTheTruth) {
  TempDir dir;
  const std::string common = " --preset tiny --quiet --set init.groundtruth_poses=true --set init.iterations=0"
                             " --set tracking.iterations=0 --set mapping.iterations=0 --set mapping.final_iterations=0"
                             " --set mapping.new_gaussians=0";
  CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "prior").string() + common);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("run --data " + tiny_dataset().string() + " --out " + (dir / "swept").string() + common +
              " --set init.event_depth=true");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "event_depth")) << r.output;  // no warning
  const host::Image depth = host::read_image(tiny_dataset() / "depth/depth_000000.exr");
  const auto prior = host::read_gaussian_ply(dir / "prior/gaussians.ply");
  const auto swept = host::read_gaussian_ply(dir / "swept/gaussians.ply");
  ASSERT_EQ(prior.size(), swept.size());
  const double fx = 130.0, fy = 130.0, cx = 79.5, cy = 59.5;  // assets/scenes/tiny_room.toml
  std::vector<double> before, after;
  for (size_t i = 0; i < prior.size(); ++i) {
    if (prior[i].mean_z == swept[i].mean_z) continue;
    const double u = fx * prior[i].mean_x / prior[i].mean_z + cx, v = fy * prior[i].mean_y / prior[i].mean_z + cy;
    const double d = depth.pixels[size_t(std::lround(v)) * depth.size.width + size_t(std::lround(u))];
    before.push_back(std::abs(prior[i].mean_z / d - 1.0));
    after.push_back(std::abs(swept[i].mean_z / d - 1.0));
  }
  ASSERT_GT(after.size(), prior.size() / 20) << "moved Gaussians (the sweep keeps depth on ~3.5% of the pixels)";
  auto median = [](std::vector<double> x) {
    std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
    return x[x.size() / 2];
  };
  EXPECT_LT(median(after), 0.22);
  EXPECT_LT(median(after), median(before));
}

TEST(CliRun, TinyRoomRegression) {
  TempDir dir;
  const fs::path out = dir / "run";
  const CliResult r = run_cli("run --data " + tiny_dataset().string() + " --out " + out.string() +
                              " --preset tiny --quiet --seed 1 --dump-every 200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "no pixel passed the loss's mask")) << r.output;  // every stage saw the map
  for (const char* file : {"trajectory.txt", "gaussians.ply", "config.toml", "log.txt", "metrics.json", "report.html",
                           "renders/images.txt", "renders/depth.txt"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  EXPECT_FALSE(fs::is_empty(out / "dumps"));
  const nlohmann::json m = nlohmann::json::parse(read_text(out / "metrics.json"));
  EXPECT_EQ(m["status"], "complete");
  const double ate_sim3 = m["ate"]["sim3"]["rmse"].get<double>();
  const double psnr = m["images"]["psnr_corrected"].get<double>();
  std::cout << "tiny-room regression: ATE sim3 " << ate_sim3 << " m, SE(3) " << m["ate"]["se3"]["rmse"]
            << " m, PSNR (corrected) " << psnr << " dB, " << m["wall_seconds"] << " s\n";
  // Thresholds: the values measured at this commit (README, "Results") with a margin.
  // Measured (lavapipe, seed 1, the tiny preset: motion sweep, the mapping's event depth over 12
  // chunks, 12-chunk bundle adjustment windows with poses free under the smoothness prior with the
  // heading on the cubic, windows of up to 400k events in the stages that fit the Gaussians and of up
  // to 30k in tracking, translation steps scaled to the scene's depth, lambda 0.5; 8-pixel tiles on
  // lavapipe since stop 37; the initial knots held at the sweep's velocity since stop 40): ATE SE(3)
  // 0.0118 m, Sim(3) 0.0081 m, PSNR 21.19 dB (the stop-38 preset, knots free in the initialisation:
  // 0.0165 m, 0.0057 m, 21.64 dB; the same with
  // 16-pixel tiles: 0.0166, 0.0050, 21.43; the stop-22 preset, 6-chunk windows and 240k events: 0.0168, 0.0056,
  // 21.60; the stop-21 preset, the geodesic for every part: 0.0154,
  // 0.0010, 21.60; the stop-18 preset, tracking's windows up to 20k: 0.0145, 0.0010, 21.56; the stop-17 preset:
  // 0.0136, 0.0009, 21.29; seed 2 of that preset: 0.0129, 0.0009, 21.55; with tracking's 20k
  // windows everywhere: 0.0165, 0.0010, 20.57). Builds that only reordered float additions moved
  // SE(3) by up to 0.01 m.
  constexpr double kAteSe3Limit = 0.025, kAteSim3Limit = 0.015, kPsnrFloor = 20.3;
  // The mapping's space sweeps ran (before the bundle adjustments after chunks 5 and 8) and moved
  // Gaussians: measured 167 / 401 pixels kept, 30 / 49 Gaussians moved (stop 38: 98 / 281, 22 / 29;
  // 16-pixel tiles: 88 / 273,
  // 23 / 23; the same with the stop-22
  // preset; the stop-21 preset: 105 /
  // 291, 25 / 29; the stop-18 preset: 104 /
  // 282, 23 / 37; the stop-17 preset: 124 / 314, 23 / 38).
  ASSERT_TRUE(m.contains("window_depth")) << m.dump(2);
  ASSERT_EQ(m["window_depth"].size(), 2u) << m["window_depth"].dump(2);
  for (const auto& w : m["window_depth"]) {
    EXPECT_GT(w["pixels_kept"].get<int>(), 30) << w.dump();
    EXPECT_GT(w["gaussians_moved"].get<int>(), 5) << w.dump();
  }
  // Tracking draws the preset's windows of at most 30k events (tracking.events_max, about a
  // chunk); the stages that fit the Gaussians draw up to window.mapping_events_max = 400k (bounded
  // by their span, 70k events and more here).
  std::map<std::string, uint64_t> longest;
  for (const auto& s : m["stages"]) {
    EXPECT_GT(s["windows"].get<uint64_t>(), 0u) << s.dump();
    longest[s["stage"].get<std::string>()] = s["longest_window_events"].get<uint64_t>();
  }
  for (const char* stage : {"init", "tracking", "mapping", "final"}) ASSERT_TRUE(longest.contains(stage)) << stage;
  EXPECT_LE(longest["tracking"], 30000u);
  EXPECT_GT(longest["tracking"], 20000u) << "tracking.events_max not applied";
  for (const char* stage : {"init", "mapping", "final"}) EXPECT_GT(longest[stage], 30000u) << stage;
  EXPECT_LT(m["ate"]["se3"]["rmse"].get<double>(), kAteSe3Limit);
  EXPECT_LT(ate_sim3, kAteSim3Limit);
  EXPECT_GT(psnr, kPsnrFloor);
  // The map's depth at the simulator's depth frames, scored at the path's Sim(3) scale and at each
  // frame's best. Measured: median relative error 0.168 and 0.141, a plane at the median true depth
  // 0.073, inverse-depth correlation 0.19 (stop 38: 0.200, 0.151, 0.071, 0.16): the map holds little
  // depth (docs/reconstruction-log.md).
  // The limit guards against a map that loses what depth it has.
  ASSERT_TRUE(m.contains("depth") && m["depth"].contains("matched")) << m.dump(2);
  EXPECT_GE(m["depth"]["matched"].get<int>(), 8) << m["depth"].dump();
  EXPECT_DOUBLE_EQ(m["depth"]["scale"].get<double>(), m["ate"]["sim3"]["scale"].get<double>());
  EXPECT_LT(m["depth"]["median_relative_error_best_scale"].get<double>(), 0.3) << m["depth"].dump();
  EXPECT_GT(m["depth"]["plane_median_relative_error"].get<double>(), 0.0) << m["depth"].dump();
}

}  // namespace
}  // namespace e2egs::testing
