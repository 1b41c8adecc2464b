// e2egs eval as a user runs it: trajectory and image modes, JSON and HTML outputs, bad input.

#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/image_io.hpp"
#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace e2egs::testing {
namespace {

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Ground truth at 20 Hz and an estimate in another frame and scale, sampled at 10 Hz 2 ms late.
struct TrajectoryFiles {
  std::filesystem::path gt, est;
};
TrajectoryFiles write_trajectories(const TempDir& dir) {
  host::Trajectory gt, est;
  const Eigen::Matrix3d R = host::so3_exp(Eigen::Vector3d(0.3, 0.2, -0.5));
  for (int i = 0; i < 60; ++i) {
    const double t = 0.05 * i, s = t / 3.0;
    const Eigen::Isometry3d T =
        host::make_pose(host::so3_exp(Eigen::Vector3d(0, 2 * s, 0)),
                        Eigen::Vector3d(std::cos(4 * s), 0.2 * std::sin(7 * s), std::sin(4 * s)));
    gt.push_back({t, T});
    if (i % 2 == 0)
      est.push_back({t + 0.002, host::make_pose(R * T.linear(), 0.5 * (R * T.translation()) + Eigen::Vector3d(1, 2, 3))});
  }
  host::write_tum(dir / "groundtruth.txt", gt);
  host::write_tum(dir / "trajectory.txt", est);
  return {dir / "groundtruth.txt", dir / "trajectory.txt"};
}

TEST(CliEval, Help) {
  const CliResult r = run_cli("eval --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "Usage") && has(r.output, "--renders")) << r.output;
}

TEST(CliEval, TrajectoryAteWithJsonAndReport) {
  TempDir dir;
  const TrajectoryFiles f = write_trajectories(dir);
  const CliResult r = run_cli("eval --est " + f.est.string() + " --gt " + f.gt.string() + " --json " +
                              (dir / "ate.json").string() + " --report " + (dir / "report.html").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "30 poses matched")) << r.output;
  EXPECT_TRUE(has(r.output, "alignment sim3 (scale 2)")) << r.output;
  EXPECT_TRUE(has(r.output, "ATE rmse")) << r.output;
  EXPECT_TRUE(has(r.output, "rotation error (degrees) rmse")) << r.output;
  const nlohmann::json j = read_json(dir / "ate.json");
  // The orientations are R's turn of the truth's, which the alignment undoes.
  EXPECT_LT(j["trajectory"]["rotation_rmse_deg"].get<double>(), 1e-5);
  EXPECT_LT(j["trajectory"]["errors"][3]["rotation_error_deg"].get<double>(), 1e-5);
  EXPECT_LT(j["trajectory"]["orientation_rmse_deg"].get<double>(), 1e-5);
  EXPECT_EQ(j["trajectory"]["matched"], 30);
  EXPECT_LT(j["trajectory"]["rmse"].get<double>(), 1e-6);  // TUM files carry 9 digits
  EXPECT_NEAR(j["trajectory"]["scale"].get<double>(), 2.0, 1e-6);
  EXPECT_EQ(j["trajectory"]["errors"].size(), 30u);
  EXPECT_FALSE(j.contains("images"));
  EXPECT_TRUE(std::filesystem::exists(dir / "report.html"));
  EXPECT_TRUE(has(dir.read("report.html"), "rotation RMSE, degrees (orientations aligned alone)"));

  const CliResult se3 = run_cli("eval --align se3 --est " + f.est.string() + " --gt " + f.gt.string());
  ASSERT_EQ(se3.exit_code, 0) << se3.output;
  EXPECT_TRUE(has(se3.output, "alignment se3")) << se3.output;
  // A 0.001 s window misses every 2 ms-late pose.
  const CliResult tight = run_cli("eval --max-dt 0.001 --est " + f.est.string() + " --gt " + f.gt.string());
  EXPECT_NE(tight.exit_code, 0);
  EXPECT_TRUE(has(tight.output, "only 0 pose(s) match")) << tight.output;
  EXPECT_TRUE(has(tight.output, "trajectory.txt against")) << tight.output;
}

// Ground-truth frames (gray, 8-bit exact) and renders of some of them.
void write_frames(const TempDir& dir) {
  std::filesystem::create_directories(dir / "seq/frames");
  std::filesystem::create_directories(dir / "run/renders");
  std::string list, renders;
  for (int k = 0; k < 5; ++k) {
    std::vector<float> p(40 * 30);
    for (size_t i = 0; i < p.size(); ++i) p[i] = static_cast<float>((i * 3 + static_cast<size_t>(k) * 17) % 180 + 30) / 255.0f;
    const std::string name = "frames/f" + std::to_string(k) + ".png";
    host::write_image(dir / "seq" / name, 40, 30, 1, p);
    list += std::to_string(0.05 * k) + " " + name + "\n";
    if (k % 2 == 0) {
      for (float& v : p) v = v * 0.8f + 0.1f;  // a different response
      host::write_image(dir / "run/renders" / ("r" + std::to_string(k) + ".png"), 40, 30, 1, p);
      renders += std::to_string(0.05 * k + 0.001) + " renders/r" + std::to_string(k) + ".png\n";
    }
  }
  dir.write("seq/images.txt", list);
  dir.write("run/images.txt", renders);
}

TEST(CliEval, ImagesPsnrSsimWithColourCorrection) {
  TempDir dir;
  write_frames(dir);
  const CliResult r = run_cli("eval --renders " + (dir / "run").string() + " --frames " +
                              (dir / "seq/images.txt").string() + " --json " + (dir / "nvs.json").string() +
                              " --report " + (dir / "nvs.html").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "images: 3 renders matched")) << r.output;
  EXPECT_TRUE(has(r.output, "PSNR")) << r.output;
  const nlohmann::json j = read_json(dir / "nvs.json")["images"];
  EXPECT_EQ(j["matched"], 3);
  EXPECT_EQ(j["per_frame"].size(), 3u);
  EXPECT_GT(j["psnr_corrected"].get<double>(), j["psnr"].get<double>());
  EXPECT_LE(j["ssim"].get<double>(), 1.0);
  EXPECT_EQ(j["psnr_cap_db"], 100.0);
  std::ifstream html(dir / "nvs.html");
  const std::string page{std::istreambuf_iterator<char>(html), std::istreambuf_iterator<char>()};
  EXPECT_TRUE(has(page, "data:image/png;base64,"));
  EXPECT_FALSE(has(page, "http"));
  // Both evaluations in one run.
  const TrajectoryFiles f = write_trajectories(dir);
  const CliResult both = run_cli("eval --est " + f.est.string() + " --gt " + f.gt.string() + " --renders " +
                                 (dir / "run/images.txt").string() + " --frames " + (dir / "seq/images.txt").string());
  EXPECT_EQ(both.exit_code, 0) << both.output;
  EXPECT_TRUE(has(both.output, "ATE rmse") && has(both.output, "SSIM")) << both.output;
}

// A tilted wall's depth at 0 and 0.1 s and a render of it at half the metric scale, 1 ms late.
void write_depths(const TempDir& dir) {
  std::filesystem::create_directories(dir / "seq/depth");
  std::filesystem::create_directories(dir / "run/depth");
  std::vector<float> d(40 * 30);
  for (size_t i = 0; i < d.size(); ++i) d[i] = 2.0f + 0.05f * float(i % 40) + 0.02f * float(i / 40);
  host::write_image(dir / "seq/depth/d0.exr", 40, 30, 1, d);
  host::write_image(dir / "seq/depth/d1.exr", 40, 30, 1, d);
  for (float& v : d) v *= 0.5f;
  host::write_image(dir / "run/depth/depth_000000.exr", 40, 30, 1, d);
  dir.write("seq/depth.txt", "# timestamp filename\n0.0 depth/d0.exr\n0.1 depth/d1.exr\n");
  dir.write("run/depth/depth.txt", "0.101 depth_000000.exr\n");
}

TEST(CliEval, DepthAtTheGivenScaleAndEachFramesBest) {
  TempDir dir;
  write_depths(dir);
  const std::string args = "eval --depths " + (dir / "run/depth").string() + " --depth-frames " +
                           (dir / "seq/depth.txt").string() + " --json " + (dir / "depth.json").string();
  const CliResult r = run_cli(args + " --depth-scale 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "depth: 1 renders matched")) << r.output;
  EXPECT_TRUE(has(r.output, "inverse-depth correlation 1.0000")) << r.output;
  const nlohmann::json j = read_json(dir / "depth.json")["depths"];
  EXPECT_EQ(j["matched"], 1);
  EXPECT_EQ(j["scale"], 2.0);
  EXPECT_NEAR(j["median_relative_error"].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(j["per_frame"][0]["best_scale"].get<double>(), 2.0, 1e-6);
  EXPECT_EQ(j["per_frame"][0]["pixels"], 1200);
  EXPECT_GT(j["plane_median_relative_error"].get<double>(), 0.05);
  EXPECT_FALSE(j.contains("trajectory"));
  const CliResult unscaled = run_cli(args);
  ASSERT_EQ(unscaled.exit_code, 0) << unscaled.output;
  EXPECT_TRUE(has(unscaled.output, "median relative error 0.5000 at scale 1")) << unscaled.output;
}

// Two run folders as `e2egs run` leaves them, one without ground truth.
void write_runs(const TempDir& dir) {
  dir.write("runs/s1/metrics.json",
            R"({"status": "complete", "seed": 1, "wall_seconds": 89.0, "gaussians": 2500,
                "ate": {"se3": {"rmse": 0.0265, "rmse_percent_of_length": 2.0},
                        "sim3": {"rmse": 0.0228, "rmse_percent_of_length": 1.75, "scale": 1.036}},
                "images": {"psnr": 16.8, "psnr_corrected": 20.25, "ssim_corrected": 0.531}})");
  dir.write("runs/s2/metrics.json",
            R"({"status": "interrupted", "seed": 2, "wall_seconds": 41.0, "gaussians": 2400,
                "images": {"error": "no render lies within 0.01 s"}})");
}

TEST(CliEval, RunsSideBySideWithTheirStatistics) {
  TempDir dir;
  write_runs(dir);
  const std::string runs = " --runs " + (dir / "runs/s1").string() + " " + (dir / "runs/s2/metrics.json").string();
  const CliResult r = run_cli("eval" + runs + " --json " + (dir / "runs.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* expected : {"SE(3) %", "Sim(3) %", "PSNR cc dB", "complete", "interrupted", "2.00", "1.036",
                               "20.25", "65.0", "2450", "runs with the figure",
                               "no render lies within 0.01 s", "1 of 2 runs did not complete"})
    EXPECT_TRUE(has(r.output, expected)) << expected << " in\n" << r.output;
  const nlohmann::json j = read_json(dir / "runs.json");
  EXPECT_EQ(j["runs"][1]["seed"], 2);
  EXPECT_TRUE(j["runs"][1]["figures"]["ate.se3.rmse"].is_null());
  EXPECT_EQ(j["summary"]["ate.se3.rmse"]["count"], 1);
  EXPECT_EQ(j["summary"]["wall_seconds"]["count"], 2);
  EXPECT_DOUBLE_EQ(j["summary"]["wall_seconds"]["mean"].get<double>(), 65.0);
  EXPECT_DOUBLE_EQ(j["summary"]["gaussians"]["median"].get<double>(), 2450.0);

  const CliResult md = run_cli("eval --markdown" + runs);
  ASSERT_EQ(md.exit_code, 0) << md.output;
  EXPECT_TRUE(has(md.output, "| run ") && has(md.output, "|---|--:|---|--:|")) << md.output;
}

TEST(CliEval, BadInputFailsWithOneLineAndNoOutput) {
  TempDir dir;
  write_frames(dir);
  const TrajectoryFiles f = write_trajectories(dir);
  dir.write("bad.txt", "# t tx ty tz qx qy qz qw\n0 0 0 0 0 0 0 1\n0.1 0 0 x 0 0 0 1\n");
  dir.write("two.txt", "0 0 0 0 0 0 0 1\n0.05 1 0 0 0 0 0 1\n");
  dir.write("run/bad_list.txt", "0.0 renders/r0.png\nlate\n");
  dir.write("run/late.txt", "9.0 renders/r0.png\n");
  dir.write("run/missing.txt", "0.0 renders/nothing.png\n");
  host::write_image(dir / "run/renders/big.png", 80, 60, 1, std::vector<float>(80 * 60, 0.5f));
  dir.write("run/big.txt", "0.0 renders/big.png\n");
  write_runs(dir);
  dir.write("runs/bad/metrics.json", R"({"status": "complete", "seed": 1, "wall_seconds": 1, "gaussians": 1,
                                         "ate": {"sim3": {"rmse": 1, "rmse_percent_of_length": 1, "scale": 1}}})");
  const std::string json = " --json " + (dir / "out.json").string();
  const std::string frames = " --frames " + (dir / "seq/images.txt").string();
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {"eval" + json, "nothing to evaluate"},
      {"eval --est " + f.est.string() + json, "--est needs --gt"},
      {"eval --renders " + (dir / "run").string() + json, "--renders needs --frames"},
      {"eval --est " + (dir / "none.txt").string() + " --gt " + f.gt.string() + json, "none.txt"},
      {"eval --est " + (dir / "bad.txt").string() + " --gt " + f.gt.string() + json, "bad.txt:3:"},
      {"eval --est " + (dir / "two.txt").string() + " --gt " + f.gt.string() + json, "at least 3"},
      {"eval --align affine --est " + f.est.string() + " --gt " + f.gt.string() + json, "'affine'"},
      {"eval --max-dt -1 --est " + f.est.string() + " --gt " + f.gt.string() + json,
       "--max-dt: '-1' is not a number >= 0"},
      {"eval --max-dt inf --est " + f.est.string() + " --gt " + f.gt.string() + json, "--max-dt: 'inf' is not"},
      {"eval --renders " + (dir / "run/bad_list.txt").string() + frames + json, "bad_list.txt:2:"},
      {"eval --renders " + (dir / "run/late.txt").string() + frames + json, "no render lies within"},
      {"eval --renders " + (dir / "run/missing.txt").string() + frames + json, "nothing.png"},
      {"eval --renders " + (dir / "run/big.txt").string() + frames + json, "is 80x60 but frame"},
      {"eval --renders " + (dir / "run").string() + " --frames " + (dir / "seq/none.txt").string() + json, "none.txt"},
      {"eval --depths " + (dir / "run").string() + json, "--depths needs --depth-frames"},
      {"eval --depth-frames " + (dir / "seq/images.txt").string() + json, "--depth-frames needs --depths"},
      {"eval --depth-scale 0 --depths " + (dir / "run/images.txt").string() + " --depth-frames " +
           (dir / "seq/images.txt").string() + json,
       "--depth-scale: '0' is not a positive number"},
      {"eval --depths " + (dir / "run/big.txt").string() + " --depth-frames " + (dir / "seq/images.txt").string() +
           json,
       "is 80x60 but ground truth"},
      {"eval --est " + f.est.string() + " --gt " + f.gt.string() + " --json " + (dir / "no/dir/x.json").string(),
       "does not exist"},
      {"eval --runs " + (dir / "runs/s3").string() + json, "runs/s3: no such run folder"},
      {"eval --runs " + (dir / "runs/s1").string() + " " + (dir / "runs/bad").string() + json,
       "runs/bad/metrics.json: missing key 'ate.se3'"},
      {"eval --runs " + (dir / "runs/s1").string() + " --est " + f.est.string() + json, "excludes"},
      {"eval --markdown --est " + f.est.string() + " --gt " + f.gt.string() + json, "requires --runs"},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli(c.args);
    EXPECT_NE(r.exit_code, 0) << c.args << "\n" << r.output;
    EXPECT_TRUE(has(r.output, c.expected)) << c.args << "\nexpected '" << c.expected << "' in:\n" << r.output;
    EXPECT_FALSE(has(r.output, "terminate called")) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.json")) << c.args;
  }
}

}  // namespace
}  // namespace e2egs::testing
