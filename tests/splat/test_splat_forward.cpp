// The GPU forward renderer against the CPU double-precision oracle (tests/reference/).

#include "host/geometry/se3.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "tests/gpu_test.hpp"
#include "tests/reference/splat_reference.hpp"
#include "tests/splat/gpu_scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace e2egs::testing {
namespace {

struct Case {
  uint32_t seed;
  int width, height;
  int count;
  uint32_t tile = 16;  // the renderer's tile edge
};

// Every scene at both tile sizes.
std::vector<Case> at_both_tile_sizes(std::initializer_list<Case> cases) {
  std::vector<Case> out;
  for (uint32_t tile : {8u, 16u})
    for (Case c : cases) {
      c.tile = tile;
      out.push_back(c);
    }
  return out;
}

// Random scenes with what breaks renderers: Gaussians behind the camera and at the near plane,
// straddling and beyond the image border, degenerate (needle-thin, huge), heavily overlapping,
// fully opaque stacks (early termination), equal depths.
std::vector<reference::Gaussian> hard_scene(std::mt19937& rng, int count, const reference::Camera& cam,
                                            const Eigen::Isometry3d& T_cw) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n;
  std::vector<reference::Gaussian> scene;
  const Eigen::Isometry3d T_wc = T_cw.inverse();
  for (int k = 0; k < count; ++k) {
    const int kind = k % 8;
    double z = 1.0 + 5.0 * u(rng);
    if (kind == 0) z = -1.0 - u(rng);        // behind the camera
    if (kind == 1) z = 0.005 + 0.02 * u(rng);  // around the near plane
    const double px = kind == 2 ? (u(rng) < 0.5 ? -8.0 : cam.width + 8.0) * u(rng) : -4.0 + (cam.width + 8.0) * u(rng);
    const double py = -4.0 + (cam.height + 8.0) * u(rng);
    reference::Gaussian g;
    g.mean = T_wc * Eigen::Vector3d(z * (px - cam.cx) / cam.fx, z * (py - cam.cy) / cam.fy, z);
    const double footprint = kind == 3 ? 0.05 : (kind == 4 ? 20.0 : 0.7 + 6.0 * u(rng));
    for (int a = 0; a < 3; ++a) g.log_scale[a] = std::log(footprint * std::fabs(z) / cam.fx) + 0.5 * n(rng);
    if (kind == 3) g.log_scale[1] -= 4;  // needle
    g.rotation = Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng));
    const double opacity = kind == 5 ? 0.999 : 0.05 + 0.9 * u(rng);
    g.opacity_logit = std::log(opacity / (1.0 - opacity));
    g.f_dc = (u(rng) - 0.5) * 4.0;  // some intensities clamp at 0
    scene.push_back(g);
  }
  if (count > 8) scene[7].mean = scene[6].mean;  // equal depth: the stable order decides
  return scene;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << "seed " << c.seed << ", " << c.width << "x" << c.height << ", " << c.count << " Gaussians, tiles of "
      << c.tile;
}

class SplatForwardTest : public GpuTest, public ::testing::WithParamInterface<Case> {};

TEST_P(SplatForwardTest, MatchesTheDoublePrecisionReference) {
  const Case c = GetParam();
  std::mt19937 rng(c.seed);
  const reference::Camera camera{0.9 * c.width, 0.9 * c.width, 0.5 * c.width - 0.3, 0.5 * c.height + 0.2, c.width, c.height};
  const Eigen::Isometry3d T_cw = host::make_pose(host::so3_exp(Eigen::Vector3d(0.1, -0.2, 0.05)), Eigen::Vector3d(0.2, -0.1, 0.3));
  const auto scene = hard_scene(rng, c.count, camera, T_cw);
  const double background = 0.25;
  const reference::RenderResult expected = reference::render(scene, camera, T_cw, {background, 1.0 / 255.0});

  const auto params = to_gpu(scene);
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), params.size(), "test gaussians");
  engine::upload(context(), gaussians, params);
  host::SplatRenderer renderer(context(), pipelines(),
                               {float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy),
                                uint32_t(c.width), uint32_t(c.height)},
                               uint32_t(params.size()), c.tile);
  ASSERT_EQ(renderer.tiles().size, c.tile);
  fill_garbage(context(), renderer.image());
  fill_garbage(context(), renderer.projected());
  renderer.render(gaussians, uint32_t(params.size()), T_cw, float(background));
  const host::SplatImages images = renderer.download_images();

  // Float32 against float64 through exp and a 3x3 chain: 1e-4 absolute on intensity and alpha;
  // depth (sum of z alpha T, z up to ~6) gets 1e-4 relative to its scale.
  double worst_intensity = 0, worst_alpha = 0, worst_depth = 0;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const size_t i = size_t(v) * c.width + u;
      worst_intensity = std::max(worst_intensity, std::fabs(images.intensity[i] - expected.intensity(v, u)));
      worst_alpha = std::max(worst_alpha, std::fabs(images.alpha[i] - expected.alpha(v, u)));
      worst_depth = std::max(worst_depth, std::fabs(images.depth[i] - expected.depth(v, u)) / 6.0);
    }
  EXPECT_LE(worst_intensity, 1e-4);
  EXPECT_LE(worst_alpha, 1e-4);
  EXPECT_LE(worst_depth, 1e-4);

  // Projection of every Gaussian that is on screen.
  const auto projected = renderer.download_projected(uint32_t(params.size()));
  const int tile = int(c.tile), tiles_x = (c.width + tile - 1) / tile, tiles_y = (c.height + tile - 1) / tile;
  EXPECT_EQ(renderer.tiles().x, uint32_t(tiles_x));
  EXPECT_EQ(renderer.tiles().y, uint32_t(tiles_y));
  auto tile_range = [&](double centre, double radius, int tiles) {
    return std::pair{std::clamp(int(std::floor((centre - radius) / tile)), 0, tiles),
                     std::clamp(int(std::floor((centre + radius) / tile)) + 1, 0, tiles)};
  };
  size_t visible = 0, visible_without_tiles = 0, tiles_listed = 0, tiles_in_squares = 0;
  for (size_t k = 0; k < scene.size(); ++k) {
    const reference::Projected& r = expected.projected[k];
    const shared::ProjectedGaussian& g = projected[k];
    if (r.culled || r.radius == 0) {
      EXPECT_EQ(g.radius, 0u) << "Gaussian " << k << " should be culled";
      continue;
    }
    if (g.radius == 0) {
      // Off screen: the GPU drops it, the oracle keeps it (no effect on the image). Only then: the
      // densifier counts a render for every visible Gaussian, so the tile lists must not decide
      // visibility (the oracle's square shrunk by a pixel, for the float radius's rounding).
      const auto [ox0, ox1] = tile_range(r.mean2d.x(), r.radius - 1.01, tiles_x);
      const auto [oy0, oy1] = tile_range(r.mean2d.y(), r.radius - 1.01, tiles_y);
      EXPECT_TRUE(ox1 <= ox0 || oy1 <= oy0) << "Gaussian " << k << " has its square on screen yet is not visible";
      continue;
    }
    ++visible;
    visible_without_tiles += g.tiles_touched == 0;
    EXPECT_NEAR(g.mean_x, r.mean2d.x(), 1e-3 * (1 + std::fabs(r.mean2d.x()))) << k;
    EXPECT_NEAR(g.mean_y, r.mean2d.y(), 1e-3 * (1 + std::fabs(r.mean2d.y()))) << k;
    EXPECT_NEAR(g.depth, r.depth, 1e-5 * r.depth) << k;
    EXPECT_NEAR(g.opacity, r.opacity, 1e-6) << k;
    EXPECT_NEAR(g.intensity, r.intensity, 1e-6) << k;
    const double conic_scale = r.conic.cwiseAbs().maxCoeff();
    for (int a = 0; a < 3; ++a) EXPECT_NEAR((&g.conic_a)[a], r.conic[a], 1e-4 * conic_scale) << k << " conic " << a;
    EXPECT_LE(std::abs(int(g.radius) - r.radius), 1) << k;  // ceil of a float may round across

    // Tiles listed: at least every tile where the oracle's alpha reaches 1/255 at a pixel centre
    // (none it needs is dropped), at most the tiles of the GPU's own radius square.
    const auto [x0, x1] = tile_range(g.mean_x, g.radius, tiles_x);
    const auto [y0, y1] = tile_range(g.mean_y, g.radius, tiles_y);
    const uint32_t square = uint32_t((x1 - x0) * (y1 - y0));
    uint32_t reached = 0;
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx) {
        bool any = false;
        for (int v = ty * tile; v < std::min(c.height, (ty + 1) * tile) && !any; ++v)
          for (int u = tx * tile; u < std::min(c.width, (tx + 1) * tile) && !any; ++u) {
            const Eigen::Vector2d d = Eigen::Vector2d(u, v) - r.mean2d;
            const double q = r.conic[0] * d.x() * d.x() + 2 * r.conic[1] * d.x() * d.y() + r.conic[2] * d.y() * d.y();
            any = r.opacity * std::exp(-0.5 * q) >= 1.0 / 255.0 * (1 + 1e-4);
          }
        reached += any;
      }
    EXPECT_GE(g.tiles_touched, reached) << k;
    EXPECT_LE(g.tiles_touched, square) << k;
    tiles_listed += g.tiles_touched;
    tiles_in_squares += square;
  }
  EXPECT_GT(visible, 0u);
  // The 1500-Gaussian scene has Gaussians whose square is on screen and whose ellipse reaches no
  // tile (11 at the time of writing): the case the visibility check above is about.
  if (scene.size() >= 1000) {
    EXPECT_GT(visible_without_tiles, 0u);
  }
  // The hard scene's elongated footprints leave tiles of their squares unreached.
  EXPECT_LT(tiles_listed, tiles_in_squares);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SplatForwardTest,
                         ::testing::ValuesIn(at_both_tile_sizes({Case{1, 32, 24, 12}, Case{2, 48, 40, 60},
                                                                 Case{3, 67, 45, 200}, Case{4, 160, 120, 1500},
                                                                 Case{5, 17, 90, 40}})),
                         [](const ::testing::TestParamInfo<Case>& test) {
                           return "seed" + std::to_string(test.param.seed) + "_" + std::to_string(test.param.width) +
                                  "x" + std::to_string(test.param.height) + "_n" + std::to_string(test.param.count) +
                                  "_tile" + std::to_string(test.param.tile);
                         });

// A tile lists every Gaussian that reaches one of its pixels, in depth order, so every pixel
// composites the same Gaussians in the same order whatever the tiles' size: the images agree to
// the bit (the entry counts do not).
TEST_F(GpuTest, SplatImagesDoNotDependOnTheTileSize) {
  std::mt19937 rng(14);
  const reference::Camera camera{120, 120, 67.3, 50.2, 133, 101};
  const Eigen::Isometry3d T_cw = host::make_pose(host::so3_exp(Eigen::Vector3d(-0.1, 0.15, 0.02)), Eigen::Vector3d(0.1, 0.2, -0.1));
  const auto params = to_gpu(hard_scene(rng, 800, camera, T_cw));
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), params.size(), "test gaussians");
  engine::upload(context(), gaussians, params);
  std::vector<host::SplatImages> images;
  std::vector<uint32_t> entries;
  for (uint32_t tile : {8u, 16u}) {
    host::SplatRenderer renderer(context(), pipelines(),
                                 {float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy),
                                  uint32_t(camera.width), uint32_t(camera.height)},
                                 uint32_t(params.size()), tile);
    fill_garbage(context(), renderer.image());
    renderer.render(gaussians, uint32_t(params.size()), T_cw, 0.2f);
    images.push_back(renderer.download_images());
    entries.push_back(renderer.intersection_count());
  }
  auto same_bits = [](const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  EXPECT_TRUE(same_bits(images[0].intensity, images[1].intensity));
  EXPECT_TRUE(same_bits(images[0].alpha, images[1].alpha));
  EXPECT_TRUE(same_bits(images[0].depth, images[1].depth));
  EXPECT_TRUE(same_bits(images[0].transmittance, images[1].transmittance));
  EXPECT_GT(entries[0], entries[1]);  // smaller tiles, more of them per Gaussian
}

TEST_F(GpuTest, SplatRendererOfNothingShowsTheBackground) {
  host::SplatRenderer renderer(context(), pipelines(), {20, 20, 9.5, 7.5, 20, 16}, 4);
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), 4, "none");
  fill_garbage(context(), renderer.image());
  renderer.render(gaussians, 0, Eigen::Isometry3d::Identity(), 0.3f);
  const auto images = renderer.download_images();
  for (float v : images.intensity) EXPECT_FLOAT_EQ(v, 0.3f);
  for (float v : images.alpha) EXPECT_FLOAT_EQ(v, 0.0f);
}

TEST_F(GpuTest, SplatNonFiniteGaussiansAreCulledAndDoNotSpread) {
  std::mt19937 rng(9);
  const reference::Camera camera{30, 30, 15.5, 11.5, 32, 24};
  auto scene = hard_scene(rng, 16, camera, Eigen::Isometry3d::Identity());
  auto params = to_gpu(scene);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  params[1].mean_x = nan;
  params[2].log_scale_y = inf;
  params[3].rot_w = params[3].rot_x = params[3].rot_y = params[3].rot_z = 0;
  params[4].opacity_logit = nan;
  params[5].f_dc = inf;
  engine::Buffer gaussians = engine::device_buffer<shared::GaussianParams>(context(), params.size(), "nan gaussians");
  engine::upload(context(), gaussians, params);
  host::SplatRenderer renderer(context(), pipelines(), {30, 30, 15.5, 11.5, 32, 24}, uint32_t(params.size()));
  renderer.render(gaussians, uint32_t(params.size()), Eigen::Isometry3d::Identity(), 0.0f);
  const auto images = renderer.download_images();
  for (size_t i = 0; i < images.intensity.size(); ++i) {
    ASSERT_TRUE(std::isfinite(images.intensity[i])) << i;
    ASSERT_TRUE(std::isfinite(images.alpha[i])) << i;
  }
  const auto projected = renderer.download_projected(uint32_t(params.size()));
  for (int k : {1, 3, 4, 5}) EXPECT_EQ(projected[k].radius, 0u) << k;
}

}  // namespace
}  // namespace e2egs::testing
