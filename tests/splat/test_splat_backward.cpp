// The GPU backward pass (rasteriser VJP, projection VJP, pose reduction) against the CPU
// double-precision oracle, in all three accumulation modes. The oracle itself is checked against
// central finite differences in tests/reference/test_splat_reference.cpp.

#include "host/geometry/se3.hpp"
#include "host/gpu/splat_backward.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "tests/gpu_test.hpp"
#include "tests/reference/reference_fixtures.hpp"
#include "tests/reference/splat_reference.hpp"
#include "tests/splat/gpu_scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace e2egs::testing {
namespace {

struct BackwardCase {
  uint32_t seed;
  int width, height;
  int count;
  host::GradientAccumulation accumulation;
  bool hard = false;
  host::SplatBackwardKernel kernel = {};
  uint32_t tile = 0;  // the tiles' edge; 0: the device's
};

// random_scene plus opaque stacks and border-straddling Gaussians.
std::vector<reference::Gaussian> hard_scene(std::mt19937& rng, int count, const reference::Camera& camera,
                                            const Eigen::Isometry3d& T_cw) {
  auto scene = random_scene(rng, count, camera, T_cw);
  const Eigen::Isometry3d T_wc = T_cw.inverse();
  for (size_t k = 0; k < scene.size(); ++k) {
    if (k % 4 == 0) {  // 0.9975: clamped to 0.99; large, so that three of them stack somewhere
      scene[k].opacity_logit = 6.0;
      scene[k].log_scale.array() += std::log(4.0);
    }
    if (k % 4 == 1) {
      const Eigen::Vector3d p = T_cw * scene[k].mean;
      const double u = (k % 8 == 1) ? -1.5 : camera.width + 0.5;  // centre just outside the image
      scene[k].mean = T_wc * Eigen::Vector3d(p.z() * (u - camera.cx) / camera.fx, p.y(), p.z());
    }
  }
  return scene;
}

void PrintTo(const BackwardCase& c, std::ostream* os) {
  *os << "seed " << c.seed << ", " << c.width << "x" << c.height << ", " << c.count << " Gaussians, "
      << host::to_string(c.accumulation) << ", tiles " << c.tile;
}

host::PinholeCamera gpu_camera(const reference::Camera& c) {
  return {float(c.fx), float(c.fy), float(c.cx), float(c.cy), uint32_t(c.width), uint32_t(c.height)};
}

// Everything one GPU backward produces, downloaded.
struct GpuGradients {
  std::vector<shared::GaussianParams> params;
  std::vector<float> mean2d;
  std::array<float, 6> pose{};
};

class SplatBackwardRun {
 public:
  SplatBackwardRun(engine::Context& context, engine::PipelineCache& cache, const reference::Camera& camera,
                   uint32_t count, host::GradientAccumulation accumulation,
                   const host::SplatBackwardKernel& kernel = {}, uint32_t tile = 0)
      : context_(context),
        renderer_(context, cache, gpu_camera(camera), count, tile),
        backward_(context, cache, count, renderer_.tiles().size, accumulation, kernel),
        gaussians_(engine::device_buffer<shared::GaussianParams>(context, count, "test gaussians")),
        param_gradients_(engine::device_buffer<shared::GaussianParams>(context, count, "test param gradients")),
        mean2d_(engine::device_buffer<float>(context, 2 * size_t{count}, "test mean2d gradients")),
        pose_(engine::device_buffer<float>(context, 16, "test pose gradients")),
        pixel_gradients_(engine::device_buffer<float>(context, 3 * gpu_camera(camera).plane_stride(), "test pixel grads")),
        count_(count) {}

  // Renders, then backpropagates `upstream` (intensity, alpha, depth planes; empty = zero).
  GpuGradients run(const std::vector<shared::GaussianParams>& params, const Eigen::Isometry3d& T_cw, float background,
                   const reference::PixelGradients& upstream, std::vector<shared::GaussianParams> initial = {}) {
    engine::upload(context_, gaussians_, params);
    renderer_.render(gaussians_, count_, T_cw, background);
    const size_t stride = renderer_.camera().plane_stride();
    std::vector<float> planes(3 * stride, std::numeric_limits<float>::quiet_NaN());  // padding is never read
    uint32_t bits = 0;
    const reference::Image* images[3] = {&upstream.intensity, &upstream.alpha, &upstream.depth};
    for (int k = 0; k < 3; ++k) {
      const reference::Image& image = *images[k];
      if (image.size() == 0) {
        std::fill(planes.begin() + k * stride, planes.begin() + (k + 1) * stride, 0.0f);
        continue;
      }
      if (k == 1) bits |= SPLAT_PIXEL_GRADIENT_ALPHA;
      if (k == 2) bits |= SPLAT_PIXEL_GRADIENT_DEPTH;
      for (Eigen::Index v = 0; v < image.rows(); ++v)
        for (Eigen::Index u = 0; u < image.cols(); ++u) planes[k * stride + v * image.cols() + u] = float(image(v, u));
    }
    engine::upload(context_, pixel_gradients_, planes);
    if (initial.empty()) initial.assign(count_, shared::GaussianParams{});
    engine::upload(context_, param_gradients_, initial);
    fill_garbage(context_, mean2d_);
    fill_garbage(context_, pose_);

    backward_.reserve(renderer_.frame());
    engine::CommandBatch batch(context_);
    backward_.record(batch, renderer_.frame(), gaussians_, BufferRange(pixel_gradients_), bits,
                     {BufferRange(param_gradients_), BufferRange(mean2d_), &pose_, 4});
    batch.submit_and_wait();

    GpuGradients out;
    out.params = engine::download<shared::GaussianParams>(context_, param_gradients_, count_);
    out.mean2d = engine::download<float>(context_, mean2d_, 2 * size_t{count_});
    const auto pose = engine::download<float>(context_, pose_, 16);
    for (int k = 0; k < 6; ++k) out.pose[k] = pose[4 + k];
    garbage_left_ = std::bit_cast<uint32_t>(pose[3]) == kGarbage && std::bit_cast<uint32_t>(pose[10]) == kGarbage;
    return out;
  }

  bool garbage_around_pose_untouched() const { return garbage_left_; }
  uint32_t intersections() const { return renderer_.intersection_count(); }

 private:
  using BufferRange = engine::BufferRange;
  engine::Context& context_;
  host::SplatRenderer renderer_;
  host::SplatBackward backward_;
  engine::Buffer gaussians_, param_gradients_, mean2d_, pose_, pixel_gradients_;
  uint32_t count_;
  bool garbage_left_ = false;
};

reference::Image random_image(std::mt19937& rng, int height, int width, double scale) {
  std::normal_distribution<double> n;
  reference::Image image(height, width);
  for (Eigen::Index k = 0; k < image.size(); ++k) image.data()[k] = scale * n(rng);
  return image;
}

std::array<double, 12> fields(const reference::GaussianGradient& g) {
  return {g.mean[0], g.mean[1], g.mean[2], g.log_scale[0], g.log_scale[1], g.log_scale[2],
          g.rotation[0], g.rotation[1], g.rotation[2], g.rotation[3], g.opacity_logit, g.f_dc};
}

std::array<double, 12> fields(const shared::GaussianParams& g) {
  return {g.mean_x, g.mean_y, g.mean_z, g.log_scale_x, g.log_scale_y, g.log_scale_z,
          g.rot_w, g.rot_x, g.rot_y, g.rot_z, g.opacity_logit, g.f_dc};
}

const char* const kFieldNames[12] = {"mean x", "mean y", "mean z", "log_scale x", "log_scale y", "log_scale z",
                                     "rot w", "rot x", "rot y", "rot z", "opacity_logit", "f_dc"};

class SplatBackwardTest : public GpuTest, public ::testing::WithParamInterface<BackwardCase> {};

// Float32 GPU against float64 oracle on the same (float-rounded) scene: per parameter type, the
// error is at most 1e-4 of that type's largest gradient magnitude (sums over hundreds of pixels in
// float, and T recovered by division over up to ~10 layers; measured below 2e-5), the pose
// 6-vector within 1e-4 of its norm. Both passes use the 1/255 alpha cutoff, so the functions are
// the same. "Hard" scenes add what stresses the VJP: near-opaque Gaussians (alpha clamped at 0.99,
// pixels that stop early, so T is recovered from a terminated traversal) and Gaussians straddling
// the image border.
TEST_P(SplatBackwardTest, MatchesTheDoublePrecisionReference) {
  const BackwardCase c = GetParam();
  if (c.accumulation == host::GradientAccumulation::FloatAtomics && !context().float_atomics())
    GTEST_SKIP() << "no float atomics on this device";
  std::mt19937 rng(c.seed);
  const reference::Camera camera{0.8 * c.width, 0.85 * c.width, 0.5 * c.width - 0.7, 0.5 * c.height + 0.4, c.width,
                                 c.height};
  const Eigen::Isometry3d T_cw = random_pose(rng, 0.4, 0.5);
  const auto scene = rounded(c.hard ? hard_scene(rng, c.count, camera, T_cw) : random_scene(rng, c.count, camera, T_cw));
  const double background = 0.2;
  reference::PixelGradients upstream{random_image(rng, c.height, c.width, 1.0), random_image(rng, c.height, c.width, 0.5),
                                     random_image(rng, c.height, c.width, 0.1)};
  const reference::RenderOptions options{background, 1.0 / 255.0};
  const auto forward = reference::render(scene, camera, T_cw, options);
  const auto expected = reference::render_backward(scene, camera, T_cw, options, forward, upstream);
  if (c.hard) {
    EXPECT_GT(forward.stopped_early.sum(), 0) << "the hard scene should stop some pixels early";
  }

  const uint32_t tile = host::splat_tile_size(context(), c.tile);
  const uint32_t pixels = c.kernel.pixels_per_invocation;
  if (pixels != 0 && tile * tile / pixels % context().info().subgroup_size != 0) {
    EXPECT_THROW(SplatBackwardRun(context(), pipelines(), camera, uint32_t(scene.size()), c.accumulation, c.kernel, c.tile),
                 engine::EngineError);
    GTEST_SKIP() << pixels << " pixels per invocation leave a partial subgroup of " << context().info().subgroup_size
                 << " lanes in tiles of " << tile << " (refused, as checked)";
  }
  SplatBackwardRun run(context(), pipelines(), camera, uint32_t(scene.size()), c.accumulation, c.kernel, c.tile);
  const GpuGradients got = run.run(to_gpu(scene), T_cw, float(background), upstream);

  std::array<double, 12> scale{};
  for (const auto& g : expected.gaussians) {
    const auto f = fields(g);
    for (int k = 0; k < 12; ++k) scale[k] = std::max(scale[k], std::fabs(f[k]));
  }
  double mean2d_scale = 0;
  for (const auto& p : expected.projected) mean2d_scale = std::max(mean2d_scale, p.mean2d.cwiseAbs().maxCoeff());
  for (size_t n = 0; n < scene.size(); ++n) {
    const auto want = fields(expected.gaussians[n]);
    const auto have = fields(got.params[n]);
    for (int k = 0; k < 12; ++k)
      EXPECT_NEAR(have[k], want[k], 1e-4 * scale[k] + 1e-12) << "Gaussian " << n << " " << kFieldNames[k];
    EXPECT_NEAR(got.mean2d[2 * n], expected.projected[n].mean2d.x(), 1e-4 * mean2d_scale) << "Gaussian " << n;
    EXPECT_NEAR(got.mean2d[2 * n + 1], expected.projected[n].mean2d.y(), 1e-4 * mean2d_scale) << "Gaussian " << n;
  }
  const double pose_norm = expected.pose.norm();
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(got.pose[k], expected.pose[k], 1e-4 * pose_norm) << "pose component " << k;
  EXPECT_TRUE(run.garbage_around_pose_untouched());
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, SplatBackwardTest,
    ::testing::Values(BackwardCase{1, 24, 20, 10, host::GradientAccumulation::EntrySlots},
                      BackwardCase{2, 45, 33, 40, host::GradientAccumulation::EntrySlots},
                      BackwardCase{3, 70, 50, 150, host::GradientAccumulation::EntrySlots},
                      BackwardCase{4, 45, 33, 40, host::GradientAccumulation::FloatAtomics},
                      BackwardCase{5, 70, 50, 150, host::GradientAccumulation::FloatAtomics},
                      BackwardCase{6, 45, 33, 40, host::GradientAccumulation::CompareAndSwap},
                      BackwardCase{7, 70, 50, 150, host::GradientAccumulation::CompareAndSwap},
                      BackwardCase{8, 50, 40, 120, host::GradientAccumulation::EntrySlots, true},
                      BackwardCase{9, 33, 47, 80, host::GradientAccumulation::CompareAndSwap, true},
                      BackwardCase{10, 64, 48, 200, host::GradientAccumulation::FloatAtomics, true},
                      // The per-component subgroup sums that devices with fewer than 8 lanes use,
                      // and the pixels per invocation of GPUs (1) and others than the device's.
                      BackwardCase{11, 70, 50, 150, host::GradientAccumulation::EntrySlots, false,
                                   {host::SubgroupSums::PerComponent, 0}},
                      BackwardCase{12, 50, 40, 120, host::GradientAccumulation::CompareAndSwap, true,
                                   {host::SubgroupSums::PerComponent, 1}},
                      BackwardCase{13, 70, 50, 150, host::GradientAccumulation::EntrySlots, true,
                                   {host::SubgroupSums::Butterfly, 1}},
                      BackwardCase{14, 45, 33, 80, host::GradientAccumulation::FloatAtomics, false,
                                   {host::SubgroupSums::Butterfly, 2}},
                      BackwardCase{15, 70, 50, 150, host::GradientAccumulation::EntrySlots, true,
                                   {host::SubgroupSums::Butterfly, 4}},
                      // Both tile sizes, whichever the device's is, with every accumulation, both
                      // sums and pixels per invocation up to the tile's edge.
                      BackwardCase{16, 70, 50, 150, host::GradientAccumulation::EntrySlots, true, {}, 8},
                      BackwardCase{17, 70, 50, 150, host::GradientAccumulation::EntrySlots, true, {}, 16},
                      BackwardCase{18, 45, 33, 40, host::GradientAccumulation::CompareAndSwap, false,
                                   {host::SubgroupSums::Butterfly, 16}, 16},
                      BackwardCase{19, 64, 48, 200, host::GradientAccumulation::FloatAtomics, true,
                                   {host::SubgroupSums::Butterfly, 8}, 16},
                      BackwardCase{20, 50, 40, 120, host::GradientAccumulation::CompareAndSwap, true,
                                   {host::SubgroupSums::Butterfly, 8}, 8},
                      BackwardCase{21, 33, 47, 80, host::GradientAccumulation::FloatAtomics, true,
                                   {host::SubgroupSums::PerComponent, 2}, 8},
                      BackwardCase{22, 45, 33, 80, host::GradientAccumulation::EntrySlots, false,
                                   {host::SubgroupSums::PerComponent, 16}, 16}),
    [](const ::testing::TestParamInfo<BackwardCase>& test) {
      std::string mode = host::to_string(test.param.accumulation);
      std::replace(mode.begin(), mode.end(), '-', '_');
      return "seed" + std::to_string(test.param.seed) + "_" + std::to_string(test.param.width) + "x" +
             std::to_string(test.param.height) + "_n" + std::to_string(test.param.count) + "_" + mode +
             (test.param.hard ? "_hard" : "") +
             (test.param.kernel.sums == host::SubgroupSums::PerComponent ? "_per_component_sums" : "") +
             (test.param.kernel.pixels_per_invocation ? fmt::format("_{}px", test.param.kernel.pixels_per_invocation) : "") +
             (test.param.tile ? fmt::format("_tile{}", test.param.tile) : "");
    });

TEST_F(GpuTest, SplatBackwardAddsToTheGradientBufferAndIsBitReproducible) {
  std::mt19937 rng(11);
  const reference::Camera camera{40, 40, 19.5, 15.5, 40, 32};
  const Eigen::Isometry3d T_cw = random_pose(rng, 0.3, 0.3);
  const auto scene = rounded(random_scene(rng, 60, camera, T_cw));
  const reference::PixelGradients upstream{random_image(rng, 32, 40, 1.0), {}, {}};
  SplatBackwardRun run(context(), pipelines(), camera, uint32_t(scene.size()), host::GradientAccumulation::EntrySlots);
  const GpuGradients first = run.run(to_gpu(scene), T_cw, 0.1f, upstream);
  const GpuGradients second = run.run(to_gpu(scene), T_cw, 0.1f, upstream);
  EXPECT_EQ(std::memcmp(first.params.data(), second.params.data(), first.params.size() * sizeof(first.params[0])), 0);
  EXPECT_EQ(std::memcmp(first.pose.data(), second.pose.data(), sizeof(first.pose)), 0);

  std::vector<shared::GaussianParams> initial(scene.size());
  for (auto& g : initial) g = shared::GaussianParams{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  const GpuGradients added = run.run(to_gpu(scene), T_cw, 0.1f, upstream, initial);
  for (size_t n = 0; n < scene.size(); ++n) {
    const auto base = fields(first.params[n]), sum = fields(added.params[n]);
    for (int k = 0; k < 12; ++k) EXPECT_FLOAT_EQ(float(sum[k]), float(base[k] + (k + 1))) << n << " " << kFieldNames[k];
  }
}

// The oracle's scenes list few entries per tile; here tiles hold several shared-memory batches
// (up to TILE_PIXELS entries each), and the two tile sizes, which differ only in the order of
// float additions, must agree as the oracle tests do.
TEST_F(GpuTest, SplatBackwardAgreesAcrossTileSizesOnADenseScene) {
  std::mt19937 rng(31);
  const reference::Camera camera{130, 130, 79.5, 59.5, 160, 120};
  const Eigen::Isometry3d T_cw = random_pose(rng, 0.2, 0.2);
  auto scene = random_scene(rng, 12000, camera, T_cw);
  std::uniform_real_distribution<double> faint(0.02, 0.06);  // so that few pixels stop early
  for (auto& g : scene) {
    const double opacity = faint(rng);
    g.opacity_logit = std::log(opacity / (1 - opacity));
  }
  scene = rounded(scene);
  const reference::PixelGradients upstream{random_image(rng, 120, 160, 1.0), random_image(rng, 120, 160, 0.5),
                                           random_image(rng, 120, 160, 0.1)};
  std::vector<GpuGradients> got;
  for (uint32_t tile : {8u, 16u}) {
    SplatBackwardRun run(context(), pipelines(), camera, uint32_t(scene.size()), host::GradientAccumulation::EntrySlots,
                         {}, tile);
    got.push_back(run.run(to_gpu(scene), T_cw, 0.2f, upstream));
    const double per_tile = double(run.intersections()) / ((160 + tile - 1) / tile * ((120 + tile - 1) / tile));
    EXPECT_GT(per_tile, 1.25 * tile * tile) << "tiles of " << tile << " should hold several batches";
  }
  std::array<double, 12> scale{};
  for (const auto& g : got[1].params)
    for (int k = 0; k < 12; ++k) scale[k] = std::max(scale[k], std::fabs(fields(g)[k]));
  for (size_t n = 0; n < scene.size(); ++n) {
    const auto a = fields(got[0].params[n]), b = fields(got[1].params[n]);
    for (int k = 0; k < 12; ++k) ASSERT_NEAR(a[k], b[k], 1e-4 * scale[k] + 1e-12) << "Gaussian " << n << " " << kFieldNames[k];
  }
  double pose_norm = 0;
  for (float v : got[1].pose) pose_norm += double(v) * v;
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(got[0].pose[k], got[1].pose[k], 1e-4 * std::sqrt(pose_norm)) << k;
}

TEST_F(GpuTest, SplatBackwardGivesCulledAndNonFiniteGaussiansZeroGradients) {
  std::mt19937 rng(5);
  const reference::Camera camera{30, 30, 15.5, 11.5, 32, 24};
  auto scene = rounded(random_scene(rng, 20, camera, Eigen::Isometry3d::Identity()));
  auto params = to_gpu(scene);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  params[1].mean_x = nan;
  params[2].mean_z = -5;  // behind the camera
  params[3].rot_w = params[3].rot_x = params[3].rot_y = params[3].rot_z = 0;
  params[4].opacity_logit = nan;
  params[5].f_dc = inf;
  const reference::PixelGradients upstream{random_image(rng, 24, 32, 1.0), {}, {}};
  for (auto mode : {host::GradientAccumulation::EntrySlots, host::GradientAccumulation::CompareAndSwap}) {
    SplatBackwardRun run(context(), pipelines(), camera, uint32_t(params.size()), mode);
    const GpuGradients got = run.run(params, Eigen::Isometry3d::Identity(), 0.0f, upstream);
    for (int n : {1, 2, 3, 4, 5}) {
      for (double v : fields(got.params[n])) EXPECT_EQ(v, 0.0) << "Gaussian " << n << " " << host::to_string(mode);
      EXPECT_EQ(got.mean2d[2 * n], 0.0f);
    }
    for (const auto& g : got.params)
      for (double v : fields(g)) EXPECT_TRUE(std::isfinite(v));
    for (float v : got.pose) EXPECT_TRUE(std::isfinite(v));
  }
}

// Pixels per invocation: 0 is the device's choice (the tile's edge on CPU devices such as
// lavapipe, fewer where that leaves a partial subgroup, 1 on GPUs); anything but a power of two up
// to the tile's edge, or a count that leaves a partial subgroup, is refused by name.
TEST(SplatBackwardLayout, PixelsPerInvocationLeaveWholeSubgroups) {
  engine::DeviceInfo device;
  device.name = "test device";
  device.type = VK_PHYSICAL_DEVICE_TYPE_CPU;
  const std::vector<std::array<uint32_t, 3>> cpu_defaults = {
      // subgroup lanes, tile, pixels per invocation
      {4, 8, 8}, {8, 8, 8}, {16, 8, 4}, {4, 16, 16}, {8, 16, 16}, {16, 16, 16}, {32, 16, 8}};
  for (const auto& [lanes, tile, pixels] : cpu_defaults) {
    device.subgroup_size = lanes;
    EXPECT_EQ(host::backward_pixels_per_invocation(device, {}, tile), pixels) << lanes << " lanes, tiles of " << tile;
  }
  device.type = VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU;
  for (const uint32_t lanes : {32u, 64u}) {
    device.subgroup_size = lanes;
    EXPECT_EQ(host::backward_pixels_per_invocation(device, {}, 8), 1u);
    EXPECT_EQ(host::backward_pixels_per_invocation(device, {}, 16), 1u);
  }
  device.subgroup_size = 32;
  EXPECT_EQ(host::backward_pixels_per_invocation(device, {{}, 2}, 8), 2u);  // 32 invocations
  try {
    host::backward_pixels_per_invocation(device, {{}, 8}, 8);
    ADD_FAILURE() << "8 invocations accepted for subgroups of 32";
  } catch (const engine::EngineError& e) {
    EXPECT_EQ(std::string(e.what()), "splat backward: 8 pixels per invocation leave 8 invocations a tile of 8 px, not "
                                     "whole subgroups of 32 lanes on test device");
  }
  device.subgroup_size = 128;  // no such device yet: even one pixel each leaves a partial subgroup
  EXPECT_THROW(host::backward_pixels_per_invocation(device, {}, 8), engine::EngineError);
}

TEST_F(GpuTest, SplatBackwardPixelsPerInvocationAreChecked) {
  const bool cpu = context().info().type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  const uint32_t lanes = context().info().subgroup_size;
  for (uint32_t tile : {8u, 16u}) {
    EXPECT_EQ(host::backward_pixels_per_invocation(context(), {}, tile),
              cpu ? std::clamp(tile * tile / lanes, 1u, tile) : 1u);
    for (uint32_t p = 1; p <= tile; p *= 2) {
      if (tile * tile / p % lanes == 0) {
        EXPECT_EQ(host::backward_pixels_per_invocation(context(), {{}, p}, tile), p);
      } else {
        EXPECT_THROW(host::backward_pixels_per_invocation(context(), {{}, p}, tile), engine::EngineError) << p;
      }
    }
    for (uint32_t p : {3u, 2 * tile}) {
      try {
        host::SplatBackward backward(context(), pipelines(), 16, tile, host::GradientAccumulation::EntrySlots, {{}, p});
        ADD_FAILURE() << p << " pixels per invocation accepted with tiles of " << tile;
      } catch (const engine::EngineError& e) {
        EXPECT_NE(std::string(e.what()).find("pixels per invocation"), std::string::npos) << e.what();
      }
    }
  }
}

// Tiles: 0 is the device's choice (8 on CPU devices, 16 elsewhere); 8 and 16 are taken, anything
// else is refused by name, and a backward refuses a frame binned with other tiles than its own.
TEST_F(GpuTest, SplatTileSizesAreCheckedAndMustAgree) {
  EXPECT_EQ(host::splat_tile_size(context(), 0), context().info().type == VK_PHYSICAL_DEVICE_TYPE_CPU ? 8u : 16u);
  for (uint32_t tile : {8u, 16u}) EXPECT_EQ(host::splat_tile_size(context(), tile), tile);
  const host::PinholeCamera camera{30, 30, 15.5, 11.5, 32, 24};
  for (uint32_t tile : {1u, 4u, 12u, 32u}) {
    try {
      host::SplatRenderer renderer(context(), pipelines(), camera, 4, tile);
      ADD_FAILURE() << "tiles of " << tile << " accepted";
    } catch (const engine::EngineError& e) {
      EXPECT_NE(std::string(e.what()).find("tiles of " + std::to_string(tile) + " px"), std::string::npos) << e.what();
    }
    EXPECT_THROW(host::SplatBackward(context(), pipelines(), 4, tile), engine::EngineError) << tile;
  }
  host::SplatRenderer renderer(context(), pipelines(), camera, 4, 16);
  EXPECT_EQ(renderer.tiles().x, 2u);
  EXPECT_EQ(renderer.tiles().y, 2u);
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), 4, "test gaussians");
  engine::upload(context(), gaussians, std::vector<shared::GaussianParams>(4, shared::GaussianParams{
                                                                                  0, 0, 2, -3, -3, -3, 1, 0, 0, 0, 2, 1}));
  renderer.render(gaussians, 4, Eigen::Isometry3d::Identity(), 0.0f);
  host::SplatBackward backward(context(), pipelines(), 4, 8);
  backward.reserve(renderer.frame());
  engine::Buffer pixel_gradients = engine::device_buffer<float>(context(), camera.plane_stride(), "test pixel grads");
  engine::Buffer param_gradients = engine::device_buffer<shared::GaussianParams>(context(), 4, "test param grads");
  engine::Buffer mean2d = engine::device_buffer<float>(context(), 8, "test mean2d grads");
  engine::Buffer pose = engine::device_buffer<float>(context(), 6, "test pose grads");
  engine::CommandBatch batch(context());
  try {
    backward.record(batch, renderer.frame(), gaussians, engine::BufferRange(pixel_gradients), 0,
                    {engine::BufferRange(param_gradients), engine::BufferRange(mean2d), &pose, 0});
    ADD_FAILURE() << "a frame of 16 px tiles went through a backward built for 8";
  } catch (const engine::EngineError& e) {
    EXPECT_NE(std::string(e.what()).find("tiles of 8 px, the frame's are 16 px"), std::string::npos) << e.what();
  }
  host::SplatRenderer other(context(), pipelines(), camera, 4, 8);
  host::SplatFrame frame = renderer.make_frame();
  EXPECT_THROW(other.render(frame, gaussians, 4, Eigen::Isometry3d::Identity(), 0.0f), engine::EngineError);
}

TEST_F(GpuTest, SplatBackwardWithoutFloatAtomicsFallsBackToCompareAndSwap) {
  engine::ContextOptions options;
  options.validation = context().validation_enabled();
  options.disable_float_atomics = true;
  engine::Context limited(options);
  engine::PipelineCache cache(limited);
  EXPECT_EQ(host::atomic_accumulation(limited), host::GradientAccumulation::CompareAndSwap);
  EXPECT_THROW(host::SplatBackward(limited, cache, 16, 0, host::GradientAccumulation::FloatAtomics), engine::EngineError);

  // The fallback gives the oracle's gradients on the limited context.
  std::mt19937 rng(21);
  const reference::Camera camera{30, 30, 15.5, 11.5, 32, 24};
  const Eigen::Isometry3d T_cw = random_pose(rng, 0.2, 0.2);
  const auto scene = rounded(random_scene(rng, 25, camera, T_cw));
  const reference::PixelGradients upstream{random_image(rng, 24, 32, 1.0), {}, {}};
  const reference::RenderOptions render_options{0.0, 1.0 / 255.0};
  const auto expected = reference::render_backward(scene, camera, T_cw, render_options,
                                                   reference::render(scene, camera, T_cw, render_options), upstream);
  SplatBackwardRun run(limited, cache, camera, uint32_t(scene.size()), host::atomic_accumulation(limited));
  const GpuGradients got = run.run(to_gpu(scene), T_cw, 0.0f, upstream);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(got.pose[k], expected.pose[k], 2e-3 * expected.pose.norm()) << k;
  EXPECT_TRUE(limited.validation_log().take().empty());
}

}  // namespace
}  // namespace e2egs::testing
