#include "host/edges/edge_init.hpp"
#include "tests/edges/edge_fixtures.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::EdgeInitParams;
using host::GaussianInit;
using host::PinholeIntrinsics;
using host::ScalarMap;

const PinholeIntrinsics kCamera{100.0, 110.0, 79.5, 59.5, 160, 120};

Eigen::Isometry3d pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.3, -0.2, 1.0);
  return T;
}

// Three straight segments in different orientations.
ScalarMap segments_map() {
  ScalarMap m(160, 120);
  draw_segment(m, {10, 20}, {150, 25});
  draw_segment(m, {30, 40}, {40, 110});
  draw_segment(m, {60, 100}, {140, 50});
  return m;
}

// Kolmogorov-Smirnov statistic of samples against a CDF.
template <class Cdf>
double ks_statistic(std::vector<double> samples, Cdf cdf) {
  std::sort(samples.begin(), samples.end());
  const double n = double(samples.size());
  double d = 0.0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const double f = cdf(samples[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}
// Asymptotic critical value at alpha = 0.01: sqrt(-ln(alpha / 2) / 2) / sqrt(n).
double ks_critical(size_t n) { return std::sqrt(-0.5 * std::log(0.005)) / std::sqrt(double(n)); }

// d uniform in 1/d: P(D <= d) = (1/d_min - 1/d) / (1/d_min - 1/d_max). The test also shows it has
// the power to reject the two near misses: uniform in depth, and the survival function 1 - F.
TEST(EdgeInit, InverseDepthSamplesFollowTheAnalyticCdf) {
  const double dmin = 0.5, dmax = 6.0;
  std::mt19937_64 rng(2024);
  std::vector<double> d(4000);
  for (double& v : d) {
    v = host::sample_inverse_depth(rng, dmin, dmax);
    ASSERT_GE(v, dmin);
    ASSERT_LE(v, dmax);
  }
  auto F = [&](double x) { return host::inverse_depth_cdf(x, dmin, dmax); };
  EXPECT_NEAR(F(dmin), 0.0, 1e-15);
  EXPECT_NEAR(F(dmax), 1.0, 1e-15);
  EXPECT_NEAR(F(1.0 / (0.5 / dmin + 0.5 / dmax)), 0.5, 1e-12);  // median at the mean inverse depth
  const double critical = ks_critical(d.size());
  EXPECT_LT(ks_statistic(d, F), critical);
  EXPECT_GT(ks_statistic(d, [&](double x) { return (x - dmin) / (dmax - dmin); }), critical);
  EXPECT_GT(ks_statistic(d, [&](double x) { return 1.0 - F(x); }), critical);
}

TEST(EdgeInit, CountsAreExact) {
  const ScalarMap map = segments_map();
  for (uint32_t total : {20000u, 1001u, 97u})
    for (double ratio : {0.3, 0.0, 0.55, 1.0}) {
      EdgeInitParams p;
      p.total = total;
      p.edge_ratio = ratio;
      const GaussianInit g = host::edge_guided_init(map, kCamera, pose(), p);
      const size_t n_g = g.edge_gaussians.size();
      ASSERT_GT(n_g, 0u);
      EXPECT_FALSE(g.no_edges);
      EXPECT_EQ(g.size(), total);
      EXPECT_EQ(g.means.size(), 3 * size_t{total});
      EXPECT_EQ(g.log_scales.size(), 3 * size_t{total});
      EXPECT_EQ(g.rotations.size(), 4 * size_t{total});
      EXPECT_EQ(g.f_dc.size(), total);
      EXPECT_EQ(g.edge_budget, size_t(std::floor(ratio * total)));
      EXPECT_EQ(g.edge_count, g.edge_budget);
      EXPECT_EQ(g.edge_count + g.random_count, total);
      EXPECT_EQ(g.depths_per_gaussian, g.edge_budget / n_g);
      EXPECT_LE(g.depths_per_gaussian * n_g, g.edge_budget);
      std::vector<size_t> per_source(n_g, 0);
      size_t random = 0;
      for (int32_t s : g.source) (s < 0 ? random : per_source.at(size_t(s))) += 1;
      EXPECT_EQ(random, g.random_count);
      // n_d each, one more for the (N_edge mod N_g) with the most points.
      size_t extra = 0;
      uint32_t min_extra = UINT32_MAX, max_plain = 0;
      for (size_t i = 0; i < n_g; ++i) {
        ASSERT_TRUE(per_source[i] == g.depths_per_gaussian || per_source[i] == g.depths_per_gaussian + 1);
        if (per_source[i] > g.depths_per_gaussian) {
          ++extra;
          min_extra = std::min(min_extra, g.edge_gaussians[i].points);
        } else {
          max_plain = std::max(max_plain, g.edge_gaussians[i].points);
        }
      }
      EXPECT_EQ(extra, g.edge_budget - g.depths_per_gaussian * n_g);
      if (extra > 0 && extra < n_g) { EXPECT_GE(min_extra, max_plain); }
    }
}

// N_edge < N_g: the N_edge best-supported 2D Gaussians get one depth each.
TEST(EdgeInit, FewerEdgeGaussiansThanTiles) {
  EdgeInitParams p;
  p.total = 10;
  p.edge_ratio = 0.5;
  const GaussianInit g = host::edge_guided_init(segments_map(), kCamera, pose(), p);
  ASSERT_GT(g.edge_gaussians.size(), 5u);
  EXPECT_EQ(g.depths_per_gaussian, 0u);
  std::vector<uint32_t> points;
  for (const auto& e : g.edge_gaussians) points.push_back(e.points);
  std::sort(points.rbegin(), points.rend());
  std::map<int32_t, int> used;
  for (int32_t s : g.source)
    if (s >= 0) ++used[s];
  ASSERT_EQ(used.size(), 5u);
  for (const auto& [s, n] : used) {
    EXPECT_EQ(n, 1);
    EXPECT_GE(g.edge_gaussians[size_t(s)].points, points[4]);
  }
  EXPECT_EQ(g.random_count, 5u);
}

TEST(EdgeInit, NoEdgesGivesAllRandomWithAWarning) {
  EdgeInitParams p;
  p.total = 500;
  const GaussianInit g = host::edge_guided_init(ScalarMap(160, 120), kCamera, pose(), p);
  EXPECT_TRUE(g.no_edges);
  EXPECT_TRUE(g.edge_gaussians.empty());
  EXPECT_EQ(g.edge_budget, 150u);
  EXPECT_EQ(g.edge_count, 0u);
  EXPECT_EQ(g.random_count, 500u);
  EXPECT_EQ(g.size(), 500u);
  EXPECT_TRUE(std::all_of(g.source.begin(), g.source.end(), [](int32_t s) { return s == -1; }));
}

// Every edge Gaussian sits on its 2D Gaussian's ray at a depth in [d_min, d_max], its axes are
// (tangent, normal, ray), and its tangent / normal axes project to the 2D extents. Float storage:
// 1e-3 px and 1e-4 relative.
TEST(EdgeInit, EdgeGaussianGeometry) {
  EdgeInitParams p;
  p.total = 3000;
  const Eigen::Isometry3d T = pose();
  const GaussianInit g = host::edge_guided_init(segments_map(), kCamera, T, p);
  const Eigen::Isometry3d T_cw = T.inverse();
  const float logit = float(std::log(0.1 / 0.9));
  std::vector<double> edge_depths;
  for (size_t i = 0; i < g.size(); ++i) {
    EXPECT_FLOAT_EQ(g.opacity_logits[i], logit);
    EXPECT_EQ(g.f_dc[i], 0.0f);
    const Eigen::Quaterniond q(g.rotations[4 * i], g.rotations[4 * i + 1], g.rotations[4 * i + 2], g.rotations[4 * i + 3]);
    EXPECT_NEAR(q.norm(), 1.0, 1e-6);
    EXPECT_GE(q.w(), 0.0);
    const Eigen::Vector3d X = T_cw * Eigen::Vector3d(g.means[3 * i], g.means[3 * i + 1], g.means[3 * i + 2]);
    EXPECT_NEAR(X.z(), g.depths[i], 1e-5 * X.z());
    EXPECT_GE(X.z(), p.depth_min * (1 - 1e-6));
    EXPECT_LE(X.z(), p.depth_max * (1 + 1e-6));
    if (g.source[i] < 0) continue;
    edge_depths.push_back(X.z());
    const auto& e = g.edge_gaussians[size_t(g.source[i])];
    const Eigen::Vector2d pixel(kCamera.fx * X.x() / X.z() + kCamera.cx, kCamera.fy * X.y() / X.z() + kCamera.cy);
    EXPECT_LT((pixel - e.mean).norm(), 1e-3);
    const Eigen::Matrix3d R = T_cw.linear() * q.normalized().toRotationMatrix();  // camera frame axes
    EXPECT_GT(R.col(2).dot(X.normalized()), 1.0 - 1e-6);  // third axis along the viewing ray
    Eigen::Matrix<double, 2, 3> J;
    J << kCamera.fx / X.z(), 0, -kCamera.fx * X.x() / (X.z() * X.z()), 0, kCamera.fy / X.z(),
        -kCamera.fy * X.y() / (X.z() * X.z());
    const Eigen::Vector3d s(std::exp(g.log_scales[3 * i]), std::exp(g.log_scales[3 * i + 1]), std::exp(g.log_scales[3 * i + 2]));
    const Eigen::Vector2d along = J * R.col(0) * s[0];
    EXPECT_NEAR(along.norm(), e.sigma_tangent, 1e-4 * e.sigma_tangent);
    EXPECT_GT(std::abs(along.normalized().dot(e.tangent)), 1.0 - 1e-6);
    EXPECT_NEAR((J * R.col(1) * s[1]).norm(), e.sigma_normal, 1e-4 * e.sigma_normal);
    EXPECT_EQ(s[1], s[2]);
    if (e.points > 20) { EXPECT_LT(s[1], 0.2 * s[0]); }  // thin across a long edge
  }
  ASSERT_EQ(edge_depths.size(), 900u);
  EXPECT_LT(ks_statistic(edge_depths, [&](double x) { return host::inverse_depth_cdf(x, p.depth_min, p.depth_max); }),
            ks_critical(edge_depths.size()));
}

// Random Gaussians are drawn over the non-edge pixels only.
TEST(EdgeInit, RandomGaussiansAvoidEdgePixels) {
  ScalarMap map(160, 120);
  for (uint32_t y = 0; y < 120; ++y)
    for (uint32_t x = 70; x < 86; ++x) map.at(x, y) = 1.0;  // 10 % of the image
  EdgeInitParams p;
  p.total = 5000;
  const GaussianInit g = host::edge_guided_init(map, kCamera, pose(), p);
  const Eigen::Isometry3d T_cw = pose().inverse();
  size_t on_edge = 0;
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.source[i] >= 0) continue;
    const Eigen::Vector3d X = T_cw * Eigen::Vector3d(g.means[3 * i], g.means[3 * i + 1], g.means[3 * i + 2]);
    const double u = kCamera.fx * X.x() / X.z() + kCamera.cx, v = kCamera.fy * X.y() / X.z() + kCamera.cy;
    const int px = int(std::floor(u + 0.5)), py = int(std::floor(v + 0.5));
    ASSERT_TRUE(px >= 0 && px < 160 && py >= 0 && py < 120) << u << "," << v;
    on_edge += map.at(uint32_t(px), uint32_t(py)) > 0.5;
  }
  // Uniform over all pixels would put 350 of the 3500 there; float rounding may move a few over.
  EXPECT_LE(on_edge, 10u);
}

TEST(EdgeInit, SeededAndValidated) {
  EdgeInitParams p;
  p.total = 800;
  const ScalarMap map = segments_map();
  const GaussianInit a = host::edge_guided_init(map, kCamera, pose(), p);
  const GaussianInit b = host::edge_guided_init(map, kCamera, pose(), p);
  EXPECT_EQ(a.means, b.means);
  EXPECT_EQ(a.log_scales, b.log_scales);
  p.seed = 2;
  EXPECT_NE(host::edge_guided_init(map, kCamera, pose(), p).means, a.means);
  const auto bad = [&](auto change) {
    EdgeInitParams q;
    change(q);
    EXPECT_THROW(host::edge_guided_init(map, kCamera, pose(), q), std::invalid_argument);
  };
  bad([](EdgeInitParams& q) { q.depth_min = 0.0; });
  bad([](EdgeInitParams& q) { q.depth_max = 0.4; });
  bad([](EdgeInitParams& q) { q.edge_ratio = 1.5; });
  bad([](EdgeInitParams& q) { q.opacity = 1.0; });
  bad([](EdgeInitParams& q) { q.neighbours = 0; });
  bad([](EdgeInitParams& q) { q.angle_threshold_deg = 0.0; });
  EXPECT_THROW(host::edge_guided_init(ScalarMap(100, 120), kCamera, pose(), p), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
