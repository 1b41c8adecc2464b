// e2egs depth as a user runs it: the space sweep of a simulated room at its ground-truth poses
// against the simulator's depth, the focus profile around those poses, and its refusals.

#include "host/io/image_io.hpp"
#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <sstream>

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
  // depth (docs/reconstruction-log.md: 7.7% measured).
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

// The focus change along a profile row ("x", "rot y (pan)", ...) at the six step multiples.
std::vector<double> profile_row(const std::string& output, const std::string& name) {
  const size_t at = output.find("\n" + name + "  ");
  if (at == std::string::npos) return {};
  std::istringstream line(output.substr(at + 1 + name.size(), output.find('\n', at + 1) - at - 1 - name.size()));
  std::vector<double> values;
  for (double v; line >> v;) values.push_back(v);
  return values;
}

TEST(CliDepth, FocusProfilePeaksAtTheTruthAndIsFlatWhereAStepLooksLikeAPan) {
  const CliResult r = run_cli("depth --data " + room().string() + " --trajectory " +
                              (room() / "groundtruth.txt").string() +
                              " --t0 0 --t1 0.3 --reference-time 0.15 --depth-min 2.5 --depth-max 6 --focus-profile 0.15");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, std::vector<double>> rows;
  for (const char* name : {"x", "y", "rot x (tilt)", "rot y (pan)", "x for pan", "y for tilt"}) {
    rows[name] = profile_row(r.output, name);
    ASSERT_EQ(rows[name].size(), 6u) << name << "\n" << r.output;
  }
  // Two steps (2 cm, 0.4 degrees) off the truth along an axis defocus the rays.
  for (const char* name : {"x", "y", "rot x (tilt)", "rot y (pan)"}) {
    EXPECT_LT(rows[name].front(), 0.0) << name << "\n" << r.output;
    EXPECT_LT(rows[name].back(), 0.0) << name << "\n" << r.output;
  }
  // A sideways step with the pan that keeps a point at the range's harmonic-mean depth in place
  // moves the room's 2.6-5 m edges by a fraction of a pixel: the focus hardly sees it (measured:
  // 0.08 against 0.41-0.43 for the step alone; docs/reconstruction-log.md, "What ray focus can and cannot tell").
  auto largest = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m = std::max(m, std::abs(x));
    return m;
  };
  auto at_two_steps = [](const std::vector<double>& v) { return std::min(std::abs(v.front()), std::abs(v.back())); };
  EXPECT_LT(largest(rows["x for pan"]), 0.5 * std::min(at_two_steps(rows["x"]), at_two_steps(rows["rot y (pan)"])))
      << r.output;
  EXPECT_LT(largest(rows["y for tilt"]), 0.5 * std::min(at_two_steps(rows["y"]), at_two_steps(rows["rot x (tilt)"])))
      << r.output;
}

TEST(CliDepth, RefusesAProfileOutsideTheEventsAndAProfileWithAnOutput) {
  TempDir dir;
  const std::string base = "depth --data " + room().string() + " --trajectory " + (room() / "groundtruth.txt").string() +
                           " --t0 0 --t1 0.3 --depth-min 2.5 --depth-max 6";
  CliResult r = run_cli(base + " --focus-profile 0.5");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--focus-profile") && has(r.output, "outside")) << r.output;
  r = run_cli(base + " --focus-profile 0.1 --out " + (dir / "c.exr").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--focus-profile") && has(r.output, "--out")) << r.output;
  r = run_cli(base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--out is required")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "c.exr"));
}

TEST(CliDepth, RefusesTimesOutsideTheTrajectoryAndAnInvertedRange) {
  TempDir dir;
  CliResult r = run_cli(sweep_command(dir / "a.exr", " --reference-time 7"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--reference-time 7 s is outside the span") && has(r.output, "groundtruth.txt"))
      << r.output;
  // NaN is outside every span (it compared false both ways and reached the pose lookup).
  r = run_cli(sweep_command(dir / "a.exr", " --reference-time nan"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--reference-time nan s is outside the span")) << r.output;
  r = run_cli("depth --data " + room().string() + " --trajectory " + (room() / "groundtruth.txt").string() +
              " --t0 0 --t1 0.3 --depth-min 6 --depth-max 2 --out " + (dir / "b.exr").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--depth-max")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a.exr") || fs::exists(dir / "b.exr"));
}

}  // namespace
}  // namespace e2egs::testing
