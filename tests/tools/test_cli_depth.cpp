// e2egs depth as a user runs it: the space sweep of a simulated room at its ground-truth poses
// against the simulator's depth, and its refusals.

#include "host/io/image_io.hpp"
#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"

#include <gtest/gtest.h>

#include <regex>

namespace e2egs::testing {
namespace {

namespace fs = std::filesystem;

const fs::path& room() {
  static TempDir dir;
  static const fs::path data = [] {
    const fs::path out = dir / "room";
    const CliResult r = run_cli(std::string("simulate --scene ") + E2EGS_SOURCE_DIR +
                                "/assets/scenes/tiny_room.toml --set duration=0.3 --quiet --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out;
  }();
  return data;
}

std::string sweep_command(const fs::path& out, const std::string& extra = "") {
  return "depth --data " + room().string() + " --trajectory " + (room() / "groundtruth.txt").string() +
         " --t0 0 --t1 0.3 --depth-min 2.5 --depth-max 6 --out " + out.string() + extra;
}

TEST(CliDepth, SweepsTheRoomToItsDepthAtTheGroundTruthPoses) {
  TempDir dir;
  const CliResult r =
      run_cli(sweep_command(dir / "depth.exr", " --groundtruth-depth " + (room() / "depth/depth_000000.exr").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex(R"(median relative error ([0-9.]+), ([0-9.]+)% within 10%)")))
      << r.output;
  // 0.3 s of the room's path is 27 cm of baseline at 2.6-5.1 m: a pixel of disparity is 6-12% of
  // depth (README, "Depth from events": 7.7% measured).
  EXPECT_LT(std::stod(m[1]), 0.10) << r.output;
  EXPECT_GT(std::stod(m[2]), 45.0) << r.output;
  const host::Image depth = host::read_image(dir / "depth.exr");
  EXPECT_EQ(depth.size.width, 160u);
  size_t kept = 0;
  for (float d : depth.pixels) {
    EXPECT_TRUE(d == 0.0f || (d >= 2.5f && d <= 6.0f)) << d;
    kept += d > 0;
  }
  EXPECT_GT(kept, depth.pixels.size() / 50);
}

TEST(CliDepth, RefusesTimesOutsideTheTrajectoryAndAnInvertedRange) {
  TempDir dir;
  CliResult r = run_cli(sweep_command(dir / "a.exr", " --reference-time 7"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "groundtruth.txt") && has(r.output, "outside the trajectory")) << r.output;
  r = run_cli("depth --data " + room().string() + " --trajectory " + (room() / "groundtruth.txt").string() +
              " --t0 0 --t1 0.3 --depth-min 6 --depth-max 2 --out " + (dir / "b.exr").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--depth-max")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a.exr") || fs::exists(dir / "b.exr"));
}

}  // namespace
}  // namespace e2egs::testing
