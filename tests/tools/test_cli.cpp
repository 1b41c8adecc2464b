// The e2egs program as a user runs it: exit codes, messages, and the files it leaves.

#include "host/io/image_io.hpp"
#include "tests/temp_dir.hpp"
#include "tests/tools/cli_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>

namespace e2egs::testing {
namespace {

// A small ECD events.txt with known contents; returns per-pixel (n+, n-) inside [t0, t1).
struct Sample {
  std::filesystem::path events;
  uint32_t width = 20, height = 10;
  std::vector<int> positive, negative;
};
Sample write_sample(const TempDir& dir, double t0, double t1) {
  Sample s;
  s.positive.assign(s.width * s.height, 0);
  s.negative.assign(s.width * s.height, 0);
  std::mt19937 rng(11);
  std::string text = "# synthetic\n";
  for (int i = 0; i < 2000; ++i) {
    const double t = i * 0.001;
    const uint32_t x = rng() % s.width, y = rng() % s.height, p = rng() % 2;
    text += std::to_string(t) + " " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(p) + "\n";
    const double t_written = std::stod(std::to_string(t));
    if (t_written >= t0 && t_written < t1) (p ? s.positive : s.negative)[y * s.width + x] += 1;
  }
  s.events = dir.write("seq/events.txt", text);
  return s;
}

TEST(Cli, VersionAndHelp) {
  const CliResult version = run_cli("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_TRUE(has(version.output, "e2egs ")) << version.output;
  for (const char* sub : {"", "devices", "accumulate", "simulate", "edges", "bench", "bench primitives",
                          "bench accumulate", "bench readers", "bench simulate", "bench edge-quality", "bench optim",
                          "bench loss", "bench splat", "run", "eval", "render"}) {
    const CliResult help = run_cli(std::string(sub) + " --help");
    EXPECT_EQ(help.exit_code, 0) << sub;
    EXPECT_TRUE(has(help.output, "Usage")) << sub << ": " << help.output;
  }
}

TEST(Cli, BenchLossTimesBothPasses) {
  const CliResult r = run_cli("bench loss --validation --width 37 --height 21 --repeats 2");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "loss forward")) << r.output;
  EXPECT_TRUE(has(r.output, "loss backward")) << r.output;
  EXPECT_FALSE(has(r.output, "vulkan ")) << "validation messages:\n" << r.output;
}

TEST(Cli, DevicesListsAUsableDevice) {
  const CliResult devices = run_cli("devices");
  EXPECT_EQ(devices.exit_code, 0) << devices.output;
  EXPECT_TRUE(has(devices.output, "usable (default)")) << devices.output;
  EXPECT_TRUE(has(devices.output, "float32 atom")) << devices.output;
}

// A device whose subgroups are narrower than it reports stops every command that builds a kernel
// with one line naming the device and what it ran (engine/primitives/subgroup_probe.hpp), and
// writes nothing. llvmpipe asked for 1024-bit vectors, twice its widest, reports 32 lanes and runs
// 16 even when the pipeline requires 32 (Mesa 22.3, Debian 12's): the one such device to hand.
TEST(Cli, ADeviceRunningNarrowerSubgroupsThanItReportsStopsWithItsName) {
  const CliResult devices = run_cli("devices");
  if (!has(devices.output, "llvmpipe")) GTEST_SKIP() << "needs llvmpipe (lavapipe):\n" << devices.output;
  TempDir dir;
  const auto out = dir.path() / "sim";
  const CliResult r = run_shell(std::string("LP_NATIVE_VECTOR_WIDTH=1024 ") + E2EGS_BINARY + " simulate --scene " +
                                E2EGS_SOURCE_DIR + "/assets/scenes/tiny_room.toml --set duration=0.05 --quiet --out " +
                                out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "e2egs: error: device 0 (llvmpipe (LLVM")) << r.output;
  EXPECT_TRUE(has(r.output, "1024 bits)) cannot run the engine's kernels: in a workgroup of 256 invocations, "
                            "invocation 0 runs in a subgroup of 16 active lanes (by ballot; 16 by subgroupAdd) where "
                            "gl_SubgroupSize is 32"))
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));

  const CliResult listed = run_shell(std::string("LP_NATIVE_VECTOR_WIDTH=1024 ") + E2EGS_BINARY + " devices");
  EXPECT_EQ(listed.exit_code, 0) << listed.output;
  EXPECT_TRUE(has(listed.output, "unusable: device 0 (llvmpipe (LLVM")) << listed.output;
  EXPECT_TRUE(has(listed.output, "runs in a subgroup of 16 active lanes")) << listed.output;
  EXPECT_FALSE(has(listed.output, "usable (default)")) << listed.output;
}

TEST(Cli, AccumulateWritesExrEqualToContrastTimesPolaritySum) {
  TempDir dir;
  const double t0 = 0.25, t1 = 1.5;
  const float contrast = 0.25f;
  const Sample s = write_sample(dir, t0, t1);
  const auto out = dir / "map.exr";
  const CliResult r = run_cli("accumulate --validation --data " + s.events.string() +
                              " --t0 0.25 --t1 1.5 --contrast 0.25 --width 20 --height 10 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "vulkan ")) << "validation messages:\n" << r.output;
  const host::Image image = host::read_image(out);
  ASSERT_EQ(image.size.width, s.width);
  ASSERT_EQ(image.size.height, s.height);
  ASSERT_EQ(image.size.channels, 1u);
  for (size_t p = 0; p < image.pixels.size(); ++p)
    EXPECT_NEAR(image.pixels[p], contrast * (s.positive[p] - s.negative[p]), 1e-6) << "pixel " << p;
}

TEST(Cli, AccumulatePngAndSensorSizeFromFrames) {
  TempDir dir;
  const Sample s = write_sample(dir, 0, 1);
  std::vector<float> frame(s.width * s.height, 0.5f);
  std::filesystem::create_directories(dir / "seq/images");
  host::write_image(dir / "seq/images/0.png", s.width, s.height, 1, frame);
  dir.write("seq/images.txt", "0.0 images/0.png\n");
  const auto out = dir / "map.png";
  // --events, the old name of --data, still works.
  const CliResult r = run_cli("accumulate --events " + (dir / "seq").string() + " --t0 0 --t1 1 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const host::Image image = host::read_image(out);
  EXPECT_EQ(image.size.width, s.width);
  EXPECT_EQ(image.size.channels, 3u);
}

// Every bad input: non-zero exit, a message naming the problem, and no output file.
TEST(Cli, BadInputFailsCleanlyWithoutOutput) {
  TempDir dir;
  const Sample s = write_sample(dir, 0, 1);
  const auto bad = dir.write("bad/events.txt", "0.1 1 2 1\n0.2 1 2 1\n0.3 1 x 1\n");
  const std::string ev = " --events " + s.events.string() + " --width 20 --height 10";
  const auto out = dir / "out.exr";
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {"accumulate" + ev + " --t0 0 --t1 1 --out " + out.string() + " --bogus", "--bogus"},
      {"frobnicate", "unknown command 'frobnicate'"},
      {"accumulate --data " + (dir / "missing.txt").string() + " --t0 0 --t1 1 --out " + out.string(), "missing.txt"},
      {"accumulate" + ev + " --t0 0 --t1 1 --out " + (dir / "no/such/dir/out.exr").string(), "does not exist"},
      {"accumulate" + ev + " --t0 50 --t1 60 --out " + out.string(), "no events in [50, 60)"},
      {"accumulate" + ev + " --t0 1 --t1 0.5 --out " + out.string(), "must be greater"},
      {"accumulate" + ev + " --t0 0 --t1 1 --device 7 --out " + out.string(), "device index 7 out of range"},
      {"accumulate" + ev + " --t0 0 --t1 1 --device no-such-gpu --out " + out.string(), "no-such-gpu"},
      {"accumulate --data " + bad.string() + " --width 20 --height 10 --t0 0 --t1 1 --out " + out.string(),
       "events.txt:3:"},
      {"accumulate --data " + s.events.string() + " --width 5 --height 5 --t0 0 --t1 1 --out " + out.string(),
       "outside the 5x5 sensor"},
      {"accumulate --data " + s.events.string() + " --t0 0 --t1 1 --out " + out.string(), "sensor size unknown"},
      {"accumulate" + ev + " --t0 0 --t1 1 --out " + (dir / "out.xyz").string(), "no image format"},
      {"accumulate" + ev + " --t0 0 --t1 1 --contrast -1 --out " + out.string(), "--contrast"},
      // An infinite C made a map of infinities and NaN (wrote it, exit 0).
      {"accumulate" + ev + " --t0 0 --t1 1 --contrast inf --out " + out.string(),
       "--contrast: 'inf' is not a positive number"},
      {"edges --data " + s.events.string() + " --width 20 --height 10 --t0 0 --t1 1 --contrast 0 --out " +
           out.string(),
       "--contrast: '0' is not a positive number"},
      // Edge-map parameters take the run config's ranges, and name the flag (NaN passed CLI::Range and
      // reached the kernel's own check, which named no flag).
      {"edges --data " + s.events.string() + " --width 20 --height 10 --t0 0 --t1 1 --overlap nan --out " +
           out.string(),
       "--overlap: 'nan' is not a number in [0, 1)"},
      {"edges --data " + s.events.string() + " --width 20 --height 10 --t0 0 --t1 1 --sigma -1 --out " + out.string(),
       "--sigma: '-1' is not a number in [0, 100]"},
      {"edges --data " + s.events.string() + " --width 20 --height 10 --t0 0 --t1 1 --angle-threshold 0 --out " +
           out.string(),
       "--angle-threshold: '0' is not a number in (0, 180]"},
      {"accumulate --data " + s.events.string() + " --width 0 --height 10 --t0 0 --t1 1 --out " + out.string(),
       "--width: '0' is not a positive number"},
      {"depth --data " + s.events.string() + " --t0 0 --t1 1 --trajectory " + s.events.string() +
           " --depth-min 0 --out " + out.string(),
       "--depth-min: '0' is not a positive number"},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli(c.args);
    EXPECT_NE(r.exit_code, 0) << c.args << "\n" << r.output;
    EXPECT_TRUE(has(r.output, c.expected)) << c.args << "\nexpected '" << c.expected << "' in:\n" << r.output;
    // One line of error, no crash dump.
    EXPECT_FALSE(has(r.output, "terminate called")) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.xyz")) << c.args;
  }
  // Nothing but the inputs is left in the folder (no temporaries).
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_TRUE(entry.path().filename() == "seq" || entry.path().filename() == "bad") << entry.path();
}

}  // namespace
}  // namespace e2egs::testing

namespace e2egs::testing {
namespace {

const std::string kTinyScene = std::string(E2EGS_SOURCE_DIR) + "/assets/scenes/tiny_room.toml";

TEST(CliSimulate, WritesBothFormatsAndAccumulateReadsThem) {
  TempDir dir;
  for (const std::string format : {"ecd", "h5"}) {
    const auto out = dir / format;
    const CliResult r = run_cli("simulate --quiet --validation --scene " + kTinyScene + " --out " + out.string() +
                         " --format " + format + " --set duration=0.12 --set render.supersample=1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_FALSE(has(r.output, "vulkan ")) << r.output;
    for (const char* name : {"calib.txt", "groundtruth.txt", "images.txt", "depth.txt", "scene.toml", "simulate.txt",
                             "frames/frame_000000.png", "depth/depth_000000.exr"})
      EXPECT_TRUE(std::filesystem::exists(out / name)) << format << ": " << name;
    EXPECT_TRUE(std::filesystem::exists(out / (format == "ecd" ? "events.txt" : "tiny_room-events_left.h5")));
    const CliResult a = run_cli("accumulate --data " + out.string() + " --t0 0.02 --t1 0.1 --out " +
                         (dir / (format + ".exr")).string());
    EXPECT_EQ(a.exit_code, 0) << a.output;
    EXPECT_TRUE(has(a.output, format == "ecd" ? "(ecd)" : "(tum-vie)")) << a.output;
  }
  // Both formats hold the same events; HDF5 stores whole microseconds, so only events within
  // 0.5 us of a window end may fall on the other side.
  const auto ecd = host::read_image(dir / "ecd.exr").pixels, h5 = host::read_image(dir / "h5.exr").pixels;
  ASSERT_EQ(ecd.size(), h5.size());
  size_t differing = 0;
  for (size_t i = 0; i < ecd.size(); ++i) differing += ecd[i] != h5[i];
  EXPECT_LE(differing, ecd.size() / 200) << differing << " of " << ecd.size() << " pixels differ";

  // The reading commands call this layout tum-vie; simulate takes that name for h5.
  const auto alias = dir / "tum-vie";
  const CliResult r = run_cli("simulate --quiet --scene " + kTinyScene + " --out " + alias.string() +
                              " --format tum-vie --set duration=0.03 --set render.supersample=1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(alias / "tiny_room-events_left.h5"));
  EXPECT_FALSE(std::filesystem::exists(alias / "events.txt"));
}

TEST(CliSimulate, RefusesToOverwriteAndReportsSceneErrors) {
  TempDir dir;
  std::filesystem::create_directories(dir / "taken");
  CliResult r = run_cli("simulate --quiet --scene " + kTinyScene + " --out " + (dir / "taken").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--force")) << r.output;
  r = run_cli("simulate --quiet --scene " + kTinyScene + " --out " + (dir / "x").string() + " --set sensor.colour=1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "'sensor.colour' is not a known scene key")) << r.output;
  r = run_cli("simulate --quiet --scene " + kTinyScene + " --out " + (dir / "x").string() + " --set duration");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "expected key=value")) << r.output;
  // The simulator times no passes, so it takes no --profile rather than ignoring it.
  r = run_cli("simulate --quiet --scene " + kTinyScene + " --out " + (dir / "x").string() + " --profile");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--profile")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  const auto bad = dir.write("bad.toml", "duration = 1\n[camera]\nwidth = \"wide\"\n");
  r = run_cli("simulate --quiet --scene " + bad.string() + " --out " + (dir / "x").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "bad.toml:3: 'camera.width' must be an integer")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

}  // namespace
}  // namespace e2egs::testing

namespace e2egs::testing {
namespace {

TEST(CliEdges, WritesTheMapWithRawAndScoresBeside) {
  TempDir dir;
  const auto data = std::string(E2EGS_SOURCE_DIR) + "/assets/samples/moving_gratings";
  const CliResult r = run_cli("edges --validation --data " + data + " --t0 0.05 --t1 0.15 --contrast 0.25 --patch-size 16 --out " +
                       (dir / "m.exr").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "vulkan ")) << r.output;
  const host::Image m = host::read_image(dir / "m.exr");
  EXPECT_EQ(m.size.width, 160u);
  float max = 0;
  for (float v : m.pixels) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
    max = std::max(max, v);
  }
  EXPECT_FLOAT_EQ(max, 1.0f);  // normalised
  EXPECT_TRUE(std::filesystem::exists(dir / "m_raw.exr"));
  EXPECT_TRUE(std::filesystem::exists(dir / "m_scores.exr"));
  // The GPU kernels and the CPU reference agree (tolerances of tests/edges/test_edge_map_gpu.cpp).
  const CliResult cpu = run_cli("edges --cpu --data " + data + " --t0 0.05 --t1 0.15 --contrast 0.25 --patch-size 16 --out " +
                         (dir / "c.exr").string());
  ASSERT_EQ(cpu.exit_code, 0) << cpu.output;
  const host::Image c = host::read_image(dir / "c.exr");
  ASSERT_EQ(c.pixels.size(), m.pixels.size());
  for (size_t i = 0; i < c.pixels.size(); ++i) ASSERT_NEAR(c.pixels[i], m.pixels[i], 1e-4) << i;
  const CliResult bad = run_cli("edges --data " + data + " --t0 0.05 --t1 0.15 --windows 1 --out " + (dir / "x.png").string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  // A patch larger than the image is named by its flag, with the sensor, before any GPU work.
  const CliResult big = run_cli("edges --data " + data + " --t0 0.05 --t1 0.15 --patch-size 200 --out " +
                                (dir / "y.png").string());
  EXPECT_NE(big.exit_code, 0);
  EXPECT_TRUE(big.output.find("--patch-size 200 exceeds the 160x120 sensor") != std::string::npos) << big.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "y.png"));
}

}  // namespace
}  // namespace e2egs::testing

namespace e2egs::testing {
namespace {

// Pixels of an 8-bit picture within one quantisation step of an RGB colour.
size_t pixels_of(const host::Image& image, std::array<float, 3> colour) {
  size_t n = 0;
  for (size_t i = 0; i + 2 < image.pixels.size(); i += 3) {
    bool same = true;
    for (int c = 0; c < 3; ++c) same = same && std::fabs(image.pixels[i + c] - colour[c]) <= 1.0f / 255;
    n += same;
  }
  return n;
}

// --init-images: the three pictures of the edge-guided initialisation, enlarged to 640 px, each
// holding its own overlay (normals in yellow, tiles and ellipses in the level colours).
TEST(CliEdges, InitImagesShowPointsTilesAndGaussians) {
  TempDir dir;
  const auto data = std::string(E2EGS_SOURCE_DIR) + "/assets/samples/moving_gratings";
  const CliResult r = run_cli("edges --cpu --data " + data + " --t0 0.05 --t1 0.15 --contrast 0.25 --init-images --out " +
                       (dir / "m.exr").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "2D edge Gaussians")) << r.output;
  const host::Image points = host::read_image(dir / "m_points.png");
  const host::Image tiles = host::read_image(dir / "m_quadtree.png");
  const host::Image gaussians = host::read_image(dir / "m_gaussians.png");
  for (const host::Image* image : {&points, &tiles, &gaussians}) {
    EXPECT_EQ(image->size.width, 640u);  // 160 px sensor, 4x
    EXPECT_EQ(image->size.channels, 3u);
  }
  EXPECT_GT(pixels_of(points, {1.0f, 0.9f, 0.1f}), 100u);  // normals
  size_t tile_rims = 0, ellipses = 0;
  for (const std::array<float, 3> level : {std::array{1.0f, 0.9f, 0.1f}, std::array{0.1f, 0.9f, 1.0f},
                                           std::array{1.0f, 0.2f, 1.0f}, std::array{1.0f, 0.55f, 0.1f}}) {
    tile_rims += pixels_of(tiles, level);
    ellipses += pixels_of(gaussians, level);
  }
  EXPECT_GT(tile_rims, 100u);
  EXPECT_GT(ellipses, 100u);
  EXPECT_EQ(pixels_of(tiles, {1.0f, 1.0f, 1.0f}), 0u);  // centres are drawn in the ellipse picture only
  EXPECT_GT(pixels_of(gaussians, {1.0f, 1.0f, 1.0f}), 9u);
}

}  // namespace
}  // namespace e2egs::testing
