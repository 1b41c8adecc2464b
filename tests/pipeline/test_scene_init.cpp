// The scene the reconstruction starts from: the edge-guided initialisation's conversion to the
// GPU layout, IncEventGS's random cube and the median depth that sets the scene scale.

#include "host/pipeline/scene_init.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

using host::pipeline::DepthImage;
using host::pipeline::median_depth;
using host::pipeline::median_depth_near;
using host::pipeline::place_at_depth;
using host::pipeline::random_cube;
using host::pipeline::to_params;

TEST(SceneInit, ToParamsCopiesEveryFieldOfEveryGaussian) {
  host::GaussianInit init;
  for (int i = 0; i < 3; ++i) {
    const float b = 10.0f * float(i);
    init.means.insert(init.means.end(), {b + 1, b + 2, b + 3});
    init.log_scales.insert(init.log_scales.end(), {b + 4, b + 5, b + 6});
    init.rotations.insert(init.rotations.end(), {b + 7, b + 8, b + 9, b + 10});
    init.opacity_logits.push_back(b + 11);
    init.f_dc.push_back(b + 12);
  }
  const auto params = to_params(init);
  ASSERT_EQ(params.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const float b = 10.0f * float(i);
    const shared::GaussianParams& g = params[i];
    // The GPU layout's 12 floats in order: mean, log-scale, quaternion (w first), opacity, f_dc.
    const float fields[12] = {g.mean_x, g.mean_y, g.mean_z, g.log_scale_x, g.log_scale_y, g.log_scale_z,
                              g.rot_w,  g.rot_x,  g.rot_y,  g.rot_z,       g.opacity_logit, g.f_dc};
    for (int k = 0; k < 12; ++k) EXPECT_EQ(fields[k], b + float(k + 1)) << "Gaussian " << i << ", field " << k;
  }
  EXPECT_TRUE(to_params(host::GaussianInit{}).empty());
}

TEST(SceneInit, RandomCubeFillsTheCubeWithIdenticalIsotropicGaussians) {
  const uint32_t n = 4096;
  const double extent = 3.0;
  const auto g = random_cube(n, extent, 0.1, 7);
  ASSERT_EQ(g.size(), n);
  const float log_scale = float(std::log(0.5 * 2.0 * extent / 16.0));  // spacing 6 / 4096^(1/3)
  const float logit = float(std::log(0.1 / 0.9));
  double sum[3] = {0, 0, 0};
  for (const shared::GaussianParams& p : g) {
    for (float c : {p.mean_x, p.mean_y, p.mean_z}) {
      EXPECT_GE(c, -extent);
      EXPECT_LE(c, extent);
    }
    sum[0] += p.mean_x, sum[1] += p.mean_y, sum[2] += p.mean_z;
    EXPECT_FLOAT_EQ(p.log_scale_x, log_scale);
    EXPECT_EQ(p.log_scale_x, p.log_scale_y);
    EXPECT_EQ(p.log_scale_x, p.log_scale_z);
    EXPECT_EQ(p.rot_w, 1.0f);
    EXPECT_EQ(p.rot_x, 0.0f);
    EXPECT_EQ(p.rot_y, 0.0f);
    EXPECT_EQ(p.rot_z, 0.0f);
    EXPECT_FLOAT_EQ(p.opacity_logit, logit);
    EXPECT_EQ(p.f_dc, 0.0f);
  }
  // Uniform on [-3, 3]: the mean of 4096 draws has a standard deviation of sqrt(3) / 64 = 0.027.
  for (double s : sum) EXPECT_NEAR(s / n, 0.0, 0.15);
}

TEST(SceneInit, RandomCubeIsDeterministicInItsSeed) {
  const auto a = random_cube(100, 2.0, 0.5, 3), b = random_cube(100, 2.0, 0.5, 3), c = random_cube(100, 2.0, 0.5, 4);
  ASSERT_EQ(a.size(), b.size());
  int differing = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].mean_x, b[i].mean_x);
    EXPECT_EQ(a[i].mean_z, b[i].mean_z);
    differing += a[i].mean_x != c[i].mean_x;
  }
  EXPECT_GT(differing, 90);
  EXPECT_TRUE(random_cube(0, 1.0, 0.5, 1).empty());
}

shared::GaussianParams at(float x, float y, float z) {
  shared::GaussianParams g{};
  g.mean_x = x, g.mean_y = y, g.mean_z = z;
  return g;
}

TEST(SceneInit, MedianDepthCountsOnlyTheGaussiansInFrontOfTheCamera) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<shared::GaussianParams> g{at(0, 0, 1), at(5, 0, 2), at(0, -3, 9), at(0, 0, -4),
                                              at(0, 0, 0), at(nan, 0, 3), at(0, 0, nan), at(0, 0, inf)};
  // In front and finite: z = 1, 2, 9 (a NaN coordinate makes the depth NaN: 0 * NaN = NaN).
  EXPECT_DOUBLE_EQ(median_depth(g, Eigen::Isometry3d::Identity()), 2.0);

  // The camera 10 units down the z axis, looking back: depths 10 - z.
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  T_cw.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_cw.translation() = Eigen::Vector3d(0, 0, 10);
  // Depths 9, 8, 1, 14, 10 (the NaN and Inf rows dropped): the median of {1, 8, 9, 10, 14} is 9.
  EXPECT_NEAR(median_depth(g, T_cw), 9.0, 1e-12);
}

TEST(SceneInit, MedianDepthIsOneWithoutAGaussianInView) {
  EXPECT_EQ(median_depth({}, Eigen::Isometry3d::Identity()), 1.0);
  EXPECT_EQ(median_depth({at(0, 0, -1), at(1, 1, 0)}, Eigen::Isometry3d::Identity()), 1.0);
}

TEST(SceneInit, PlaceAtDepthSlidesAlongTheRayAndKeepsTheFootprint) {
  const host::PinholeCamera camera{100.0f, 90.0f, 15.5f, 11.5f, 32, 24};
  DepthImage depth{32, 24, std::vector<float>(32 * 24, 0.0f)};
  for (uint32_t v = 0; v < 24; ++v)
    for (uint32_t u = 0; u < 32; ++u) depth.depth[v * 32 + u] = 2.0f + 0.1f * float(u) + 0.05f * float(v);
  depth.depth[5 * 32 + 7] = 0.0f;  // unknown
  depth.depth[6 * 32 + 8] = std::numeric_limits<float>::quiet_NaN();

  auto at_pixel = [&](double u, double v, double z) {
    shared::GaussianParams g{};
    g.mean_x = float((u - camera.cx) / camera.fx * z), g.mean_y = float((v - camera.cy) / camera.fy * z);
    g.mean_z = float(z);
    g.log_scale_x = -3.0f, g.log_scale_y = -2.5f, g.log_scale_z = -4.0f;
    g.rot_w = 1.0f, g.opacity_logit = 0.25f, g.f_dc = -0.5f;
    return g;
  };
  std::vector<shared::GaussianParams> gaussians = {
      at_pixel(3.4, 2.4, 5.0),    // moves to depth(3, 2): integer coordinates are pixel centres
      at_pixel(20.6, 16.7, 1.0),  // moves to depth(21, 17)
      at_pixel(7.2, 4.8, 4.0),    // unknown depth: stays
      at_pixel(8.3, 6.1, 4.0),    // NaN depth: stays
      at_pixel(31.6, 5.0, 3.0),   // outside the image: stays
  };
  shared::GaussianParams behind = at_pixel(10.0, 10.0, 2.0);
  behind.mean_x = -behind.mean_x, behind.mean_y = -behind.mean_y, behind.mean_z = -2.0f;  // projects inside, behind
  gaussians.push_back(behind);
  const std::vector<shared::GaussianParams> before = gaussians;

  EXPECT_EQ(place_at_depth(gaussians, camera, depth), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const shared::GaussianParams &a = before[i], &b = gaussians[i];
    const long u = std::lround(camera.fx * a.mean_x / a.mean_z + camera.cx);
    const long v = std::lround(camera.fy * a.mean_y / a.mean_z + camera.cy);
    const double d = depth.depth[v * 32 + u], ratio = d / a.mean_z;
    EXPECT_FLOAT_EQ(b.mean_z, float(d)) << i;
    // The same pixel, the same footprint in the first view, nothing else touched.
    EXPECT_NEAR(b.mean_x / b.mean_z, a.mean_x / a.mean_z, 1e-6) << i;
    EXPECT_NEAR(b.mean_y / b.mean_z, a.mean_y / a.mean_z, 1e-6) << i;
    EXPECT_NEAR(b.log_scale_x, a.log_scale_x + std::log(ratio), 1e-5) << i;
    EXPECT_NEAR(b.log_scale_y, a.log_scale_y + std::log(ratio), 1e-5) << i;
    EXPECT_NEAR(b.log_scale_z, a.log_scale_z + std::log(ratio), 1e-5) << i;
    EXPECT_EQ(b.rot_w, a.rot_w);
    EXPECT_EQ(b.opacity_logit, a.opacity_logit);
    EXPECT_EQ(b.f_dc, a.f_dc);
  }
  for (size_t i = 2; i < gaussians.size(); ++i) {
    EXPECT_EQ(gaussians[i].mean_x, before[i].mean_x) << i;
    EXPECT_EQ(gaussians[i].mean_z, before[i].mean_z) << i;
    EXPECT_EQ(gaussians[i].log_scale_x, before[i].log_scale_x) << i;
  }
}

TEST(SceneInit, PlaceAtDepthWorksInTheGivenView) {
  // A reference view away from the world origin: the Gaussian slides along that view's ray (its
  // camera centre, its old and new means collinear), to the depth along that view's axis.
  const host::PinholeCamera camera{100.0f, 90.0f, 15.5f, 11.5f, 32, 24};
  DepthImage depth{32, 24, std::vector<float>(32 * 24, 3.0f)};
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  T_cw.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, -0.1).normalized()).toRotationMatrix();
  T_cw.translation() = Eigen::Vector3d(0.4, -0.2, 1.5);
  const Eigen::Isometry3d T_wc = T_cw.inverse(Eigen::Isometry);
  const Eigen::Vector3d X_camera((10.2 - 15.5) / 100.0 * 6.0, (14.7 - 11.5) / 90.0 * 6.0, 6.0);
  const Eigen::Vector3d X = T_wc * X_camera;
  shared::GaussianParams g{};
  g.mean_x = float(X.x()), g.mean_y = float(X.y()), g.mean_z = float(X.z());
  g.log_scale_x = g.log_scale_y = g.log_scale_z = -3.0f;
  g.rot_w = 1.0f;
  std::vector<shared::GaussianParams> gaussians = {g};
  ASSERT_EQ(place_at_depth(gaussians, camera, depth, T_cw), 1u);
  const Eigen::Vector3d placed(gaussians[0].mean_x, gaussians[0].mean_y, gaussians[0].mean_z);
  const Eigen::Vector3d expected = T_wc * (X_camera * 0.5);
  EXPECT_LT((placed - expected).norm(), 1e-5);
  EXPECT_NEAR((T_cw * placed).z(), 3.0, 1e-5);
  EXPECT_NEAR(gaussians[0].log_scale_x, -3.0 + std::log(0.5), 1e-5);
  // With the identity the same Gaussian is somewhere else in the image, at another depth.
  std::vector<shared::GaussianParams> in_world = {g};
  place_at_depth(in_world, camera, depth);
  EXPECT_GT((Eigen::Vector3d(in_world[0].mean_x, in_world[0].mean_y, in_world[0].mean_z) - expected).norm(), 0.1);
}

TEST(SceneInit, PlaceAtDepthRejectsADepthImageOfAnotherSize) {
  std::vector<shared::GaussianParams> gaussians(1);
  const host::PinholeCamera camera{100.0f, 100.0f, 16.0f, 12.0f, 32, 24};
  EXPECT_THROW(place_at_depth(gaussians, camera, DepthImage{24, 32, std::vector<float>(24 * 32, 1.0f)}),
               std::invalid_argument);
  EXPECT_THROW(place_at_depth(gaussians, camera, DepthImage{32, 24, std::vector<float>(10, 1.0f)}),
               std::invalid_argument);
}

TEST(SceneInit, MedianDepthNearTakesTheBoxAroundThePixelAndWidensItWhenEmpty) {
  // 8 x 6, unknown (0, NaN, negative, infinite) but for a 2 m patch at the left and a 5 m column at the right.
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  DepthImage depth{8, 6, std::vector<float>(48, 0.0f)};
  for (uint32_t i = 0; i < 48; ++i) depth.depth[i] = (i % 3 == 0) ? nan : (i % 3 == 1 ? -1.0f : inf);
  for (uint32_t y = 0; y < 3; ++y)
    for (uint32_t x = 0; x < 2; ++x) depth.depth[y * 8 + x] = 2.0f + 0.1f * float(y);  // 2.0, 2.1, 2.2
  for (uint32_t y = 0; y < 6; ++y) depth.depth[y * 8 + 7] = 5.0f;
  EXPECT_FLOAT_EQ(median_depth_near(depth, 1, 1, 1), 2.1f);  // the patch only
  EXPECT_FLOAT_EQ(median_depth_near(depth, 7, 5, 1), 5.0f);  // the column only
  // Nothing within 1 px of (5, 5): the box doubles to 2, which reaches the column but not the patch.
  EXPECT_FLOAT_EQ(median_depth_near(depth, 5, 5, 1), 5.0f);
  // From (3, 4) the box of 2 reaches one patch pixel, (1, 2), and no column pixel.
  EXPECT_FLOAT_EQ(median_depth_near(depth, 3, 4, 1), 2.2f);
  EXPECT_FLOAT_EQ(median_depth_near(depth, 3, 1, 1), 2.1f) << "the patch is within 2 of (3, 1), the column is not";
  // Radius 0: the whole image, 6 values at 2-2.2 and 6 at 5 (the upper median).
  EXPECT_FLOAT_EQ(median_depth_near(depth, 4, 5, 0), 5.0f);
  EXPECT_FLOAT_EQ(median_depth_near(depth, 100, 100, 1), 5.0f) << "a pixel outside is clamped to the image";
  EXPECT_EQ(median_depth_near(DepthImage{8, 6, std::vector<float>(48, nan)}, 3, 3, 2), 0.0);
  EXPECT_EQ(median_depth_near(DepthImage{}, 0, 0, 2), 0.0);
  EXPECT_EQ(median_depth_near(DepthImage{8, 6, std::vector<float>(5, 1.0f)}, 0, 0, 2), 0.0) << "inconsistent size";
}

}  // namespace
}  // namespace e2egs::testing
