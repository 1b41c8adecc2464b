// e2egs render as a user runs it: renders along a trajectory or at listed times, the images.txt
// that eval reads, expected depth, agreement with SplatRenderer, refusals and bad input.

#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/eval/frame_list.hpp"
#include "host/io/gaussian_ply.hpp"
#include "host/io/image_io.hpp"
#include "tests/gpu_test.hpp"
#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace e2egs::testing {
namespace {

constexpr uint32_t kWidth = 48, kHeight = 32;
constexpr float kBackground = 0.1f;

shared::GaussianParams gaussian(float x, float y, float z, float scale, float opacity, float f_dc) {
  const float s = std::log(scale);
  return {x, y, z, s, s, s, 1, 0, 0, 0, std::log(opacity / (1 - opacity)), f_dc};
}

// Three Gaussians in front of the camera (one on the optical axis of the first pose), one behind.
// Three poses 0.1 s apart, moving right and turning a little; a 48x32 pinhole camera.
struct Scene {
  std::filesystem::path ply, trajectory, calib;
};
Scene write_scene(const TempDir& dir) {
  const std::vector<shared::GaussianParams> g = {gaussian(0, 0, 2, 0.15f, 0.9f, 1.0f),
                                                 gaussian(0.4f, 0.25f, 3, 0.2f, 0.6f, -0.5f),
                                                 gaussian(-0.3f, -0.2f, 2.5f, 0.1f, 0.8f, 0.5f),
                                                 gaussian(0, 0, -2, 0.5f, 0.9f, 1.0f)};
  host::write_gaussian_ply(dir / "scene.ply", g);
  host::Trajectory trajectory;
  for (int k = 0; k < 3; ++k)
    trajectory.push_back({0.1 * k, host::make_pose(host::so3_exp(Eigen::Vector3d(0, 0.02 * k, 0)),
                                                   Eigen::Vector3d(0.05 * k, 0, 0))});
  host::write_tum(dir / "trajectory.txt", trajectory);
  dir.write("seq/calib.txt", "40 40 23.5 15.5 0 0 0 0 0\n");
  return {dir / "scene.ply", dir / "trajectory.txt", dir / "seq/calib.txt"};
}

std::string scene_args(const Scene& s) {
  return " --ply " + s.ply.string() + " --trajectory " + s.trajectory.string() + " --calib " + s.calib.string();
}
const std::string kSize = " --width 48 --height 32";

TEST(CliRender, Help) {
  const CliResult r = run_cli("render --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "Usage") && has(r.output, "--times") && has(r.output, "undistorted")) << r.output;
}

TEST(CliRender, RendersEveryPoseWithAFrameListAndDepth) {
  TempDir dir;
  const Scene s = write_scene(dir);
  const auto out = dir / "renders";
  const CliResult r = run_cli("render --validation --depth --background 0.1" + scene_args(s) + kSize + " --out " +
                              out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "vulkan ")) << "validation messages:\n" << r.output;
  EXPECT_TRUE(has(r.output, "frame 3 of 3")) << r.output;
  EXPECT_TRUE(has(r.output, "3 renders with expected depth (48x32) of 4 Gaussians")) << r.output;

  const std::vector<host::ListedFrame> renders = host::read_frame_list(out / "images.txt");
  const std::vector<host::ListedFrame> depths = host::read_frame_list(out / "depth.txt");
  ASSERT_EQ(renders.size(), 3u);
  ASSERT_EQ(depths.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(renders[k].t, 0.1 * double(k), 1e-9);
    EXPECT_EQ(renders[k].path, out / ("render_00000" + std::to_string(k) + ".png"));
    EXPECT_EQ(depths[k].path, out / ("depth_00000" + std::to_string(k) + ".exr"));
    const host::Image image = host::read_image(renders[k].path);
    EXPECT_EQ(image.size.width, kWidth);
    EXPECT_EQ(image.size.height, kHeight);
    EXPECT_EQ(image.size.channels, 1u);
  }
  // The Gaussian on the first pose's optical axis lights the image centre; a corner that no
  // Gaussian reaches shows the background, with depth 0 where nothing was hit.
  const host::Image first = host::read_image(renders[0].path);
  const size_t centre = 15 * kWidth + 23, corner = 0;
  EXPECT_GT(first.pixels[centre], kBackground + 0.3f);
  EXPECT_NEAR(first.pixels[corner], kBackground, 1.0 / 255);  // 8 bits, rounded
  const host::Image depth = host::read_image(depths[0].path);
  EXPECT_NEAR(depth.pixels[centre], 2.0, 0.05);
  EXPECT_EQ(depth.pixels[corner], 0.0f);

  // eval pairs the renders with their own list: identical images, PSNR capped at 100 dB.
  const CliResult e = run_cli("eval --renders " + out.string() + " --frames " + (out / "images.txt").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_TRUE(has(e.output, "images: 3 renders matched")) << e.output;
  EXPECT_TRUE(has(e.output, "PSNR 100.0000 dB")) << e.output;
}

TEST(CliRender, ListedTimesInterpolateAndSkipThoseOutsideTheTrajectory) {
  TempDir dir;
  const Scene s = write_scene(dir);
  // The image size comes from the first frame of the images.txt beside calib.txt.
  std::filesystem::create_directories(dir / "seq/frames");
  host::write_image(dir / "seq/frames/a.png", kWidth, kHeight, 1, std::vector<float>(kWidth * kHeight, 0.5f));
  dir.write("seq/images.txt", "# t path\n-0.1 frames/a.png\n0.05 frames/a.png\n0.15 frames/a.png\n0.3 frames/a.png\n");
  const auto out = dir / "at_frames";
  const CliResult r = run_cli("render --quiet --times " + (dir / "seq/images.txt").string() + scene_args(s) +
                              " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "skipped 2 of the 4 times")) << r.output;
  EXPECT_FALSE(has(r.output, "frame 1 of")) << r.output;  // --quiet
  const std::vector<host::ListedFrame> renders = host::read_frame_list(out / "images.txt");
  ASSERT_EQ(renders.size(), 2u);
  EXPECT_NEAR(renders[0].t, 0.05, 1e-9);
  EXPECT_NEAR(renders[1].t, 0.15, 1e-9);
  EXPECT_EQ(host::read_image_size(renders[1].path).width, kWidth);
  EXPECT_FALSE(std::filesystem::exists(out / "depth.txt"));
  // Against the ground-truth list itself: the two renders pair with their frames.
  const CliResult e = run_cli("eval --renders " + out.string() + " --frames " + (dir / "seq/images.txt").string());
  EXPECT_EQ(e.exit_code, 0) << e.output;
  EXPECT_TRUE(has(e.output, "images: 2 renders matched")) << e.output;
}

TEST(CliRender, RefusesANonEmptyFolderUnlessForcedAndReplacesItWhole) {
  TempDir dir;
  const Scene s = write_scene(dir);
  std::filesystem::create_directories(dir / "empty");
  const CliResult empty = run_cli("render --quiet" + scene_args(s) + kSize + " --out " + (dir / "empty").string());
  ASSERT_EQ(empty.exit_code, 0) << empty.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "empty/render_000002.png"));

  dir.write("taken/keep.txt", "mine\n");
  const CliResult refused = run_cli("render --quiet" + scene_args(s) + kSize + " --out " + (dir / "taken").string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_TRUE(has(refused.output, "taken: exists and is not empty (pass --force to replace it)")) << refused.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "taken/keep.txt"));

  const CliResult forced =
      run_cli("render --quiet --force" + scene_args(s) + kSize + " --out " + (dir / "taken").string() + "/");
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "taken/keep.txt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "taken/images.txt"));
  // Even --force never removes a folder that holds an input.
  const CliResult inputs = run_cli("render --quiet --force" + scene_args(s) + kSize + " --out " + dir.path().string());
  EXPECT_NE(inputs.exit_code, 0);
  EXPECT_TRUE(has(inputs.output, "holds the input")) << inputs.output;
  EXPECT_TRUE(std::filesystem::exists(s.ply));
}

// Renders the same PLY at the same pose in-process: the PNG holds that image, rounded to 8 bits.
class CliRenderGpu : public GpuTest {};

TEST_F(CliRenderGpu, PngEqualsTheSplatRendererImage) {
  TempDir dir;
  const Scene s = write_scene(dir);
  dir.write("times.txt", "0.125 x.png\n");  // between poses: interpolated
  const auto out = dir / "renders";
  const CliResult r = run_cli("render --quiet --background 0.1 --times " + (dir / "times.txt").string() +
                              scene_args(s) + kSize + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const std::vector<shared::GaussianParams> params = host::read_gaussian_ply(s.ply);
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), params.size(), "test gaussians");
  engine::upload(context(), gaussians, params);
  host::SplatRenderer renderer(context(), pipelines(), {40, 40, 23.5f, 15.5f, kWidth, kHeight},
                               uint32_t(params.size()));
  const Eigen::Isometry3d T_cw = host::read_tum(s.trajectory).pose_at(0.125).inverse();
  renderer.render(gaussians, uint32_t(params.size()), T_cw, kBackground);
  const host::SplatImages expected = renderer.download_images();

  const host::Image png = host::read_image(out / "render_000000.png");
  ASSERT_EQ(png.pixels.size(), expected.intensity.size());
  float worst = 0, brightest = 0;
  for (size_t i = 0; i < png.pixels.size(); ++i) {
    worst = std::max(worst, std::fabs(png.pixels[i] - std::clamp(expected.intensity[i], 0.0f, 1.0f)));
    brightest = std::max(brightest, expected.intensity[i]);
  }
  EXPECT_LE(worst, 1.0f / 255 + 1e-6f);
  EXPECT_GT(brightest, kBackground + 0.3f);  // the comparison saw the Gaussians, not only background
}

TEST(CliRender, StopsCleanlyOnCtrlC) {
  TempDir dir;
  const Scene s = write_scene(dir);
  host::Trajectory long_trajectory;
  for (int k = 0; k < 100000; ++k) long_trajectory.push_back({0.001 * k, Eigen::Isometry3d::Identity()});
  host::write_tum(dir / "long.txt", long_trajectory);
  const auto out = dir / "renders";
  const auto log = dir / "log.txt";
  // A background job of a non-interactive shell starts with SIGINT ignored; the command installs
  // its handler before rendering, so the signal is sent once the progress line shows.
  const std::string command = std::string(E2EGS_BINARY) + " render --ply " + s.ply.string() + " --trajectory " +
                              (dir / "long.txt").string() + " --calib " + s.calib.string() + kSize + " --out " +
                              out.string() + " > " + log.string() + " 2>&1 & pid=$!; " +
                              "for i in $(seq 600); do grep -q 'frame 3 of' " + log.string() +
                              " && break; sleep 0.1; done; kill -INT $pid; wait $pid; echo rc=$?; cat " + log.string();
  const CliResult r = run_shell(command);
  EXPECT_TRUE(has(r.output, "rc=1")) << r.output;
  EXPECT_TRUE(has(r.output, "interrupted: nothing written")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_FALSE(has(entry.path().filename().string(), ".tmp-")) << entry.path();
}

// Every bad input: non-zero exit, one line naming the file, line or flag, and no output folder.
TEST(CliRender, BadInputFailsWithOneLineAndNoOutput) {
  TempDir dir;
  const Scene s = write_scene(dir);
  host::write_gaussian_ply(dir / "none.ply", {});
  dir.write("garbled.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  dir.write("text.ply", "hello\n");
  dir.write("bad_traj.txt", "0 0 0 0 0 0 0 1\n0.1 0 0 x 0 0 0 1\n");
  dir.write("empty_traj.txt", "# t tx ty tz qx qy qz qw\n");
  dir.write("bad_calib/calib.txt", "40 40 23.5\n");
  dir.write("bad_times.txt", "0.05 a.png\nlate\n");
  dir.write("late_times.txt", "5 a.png\n6 b.png\n");
  dir.write("no_times.txt", "# nothing\n");
  const std::string out = " --out " + (dir / "out").string();
  const std::string ply = " --ply " + s.ply.string(), traj = " --trajectory " + s.trajectory.string(),
                    calib = " --calib " + s.calib.string();
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {"render" + traj + calib + kSize + out + " --ply " + (dir / "missing.ply").string(), "missing.ply"},
      {"render" + traj + calib + kSize + out + " --ply " + (dir / "text.ply").string(), "text.ply: not a PLY file"},
      {"render" + traj + calib + kSize + out + " --ply " + (dir / "garbled.ply").string(), "garbled.ply"},
      {"render" + traj + calib + kSize + out + " --ply " + (dir / "none.ply").string(), "none.ply: holds no Gaussians"},
      {"render" + ply + calib + kSize + out + " --trajectory " + (dir / "missing.txt").string(), "missing.txt"},
      {"render" + ply + calib + kSize + out + " --trajectory " + (dir / "bad_traj.txt").string(), "bad_traj.txt:2:"},
      {"render" + ply + calib + kSize + out + " --trajectory " + (dir / "empty_traj.txt").string(),
       "empty_traj.txt: holds no poses"},
      {"render" + ply + traj + kSize + out + " --calib " + (dir / "bad_calib/calib.txt").string(), "calib.txt:1:"},
      {"render" + ply + traj + kSize + out + " --calib " + (dir / "nocalib.txt").string(), "nocalib.txt"},
      {"render" + ply + traj + calib + out, "image size unknown: pass --width and --height"},
      {"render" + ply + traj + calib + out + " --width 48", "--width requires --height"},
      {"render" + ply + traj + calib + out + " --width 100000 --height 10", "at most 16384"},
      {"render" + ply + traj + calib + kSize + out + " --times " + (dir / "bad_times.txt").string(),
       "bad_times.txt:2:"},
      {"render" + ply + traj + calib + kSize + out + " --times " + (dir / "late_times.txt").string(),
       "late_times.txt: none of its 2 times lies within"},
      {"render" + ply + traj + calib + kSize + out + " --times " + (dir / "no_times.txt").string(),
       "no_times.txt: lists no frames"},
      {"render" + ply + traj + calib + kSize + out + " --at-poses --times " + (dir / "late_times.txt").string(),
       "excludes"},
      {"render" + ply + traj + calib + kSize + out + " --bogus", "--bogus"},
      {"render" + ply + traj + calib + kSize, "--out is required"},
      {"render" + ply + traj + calib + kSize + out + " --background 2", "--background: '2' is not a number in [0, 1]"},
      {"render" + ply + traj + calib + kSize + out + " --background nan",
       "--background: 'nan' is not a number in [0, 1]"},
      {"render" + ply + traj + calib + kSize + out + " --device 7", "device index 7 out of range"},
      {"render" + ply + traj + calib + kSize + " --out " + (dir / "no/such/out").string(), "does not exist"},
      {"render" + ply + traj + calib + kSize + " --out " + s.ply.string(), "exists and is not a folder"},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli(c.args);
    EXPECT_NE(r.exit_code, 0) << c.args << "\n" << r.output;
    EXPECT_TRUE(has(r.output, c.expected)) << c.args << "\nexpected '" << c.expected << "' in:\n" << r.output;
    EXPECT_FALSE(has(r.output, "terminate called")) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << c.args;
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_FALSE(has(entry.path().filename().string(), ".tmp-")) << entry.path();
}

}  // namespace
}  // namespace e2egs::testing
