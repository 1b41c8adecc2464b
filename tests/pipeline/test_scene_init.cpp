// The scene the reconstruction starts from: the edge-guided initialisation's conversion to the
// GPU layout, IncEventGS's random cube and the median depth that sets the scene scale.

#include "host/pipeline/scene_init.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

using host::pipeline::median_depth;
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

}  // namespace
}  // namespace e2egs::testing
