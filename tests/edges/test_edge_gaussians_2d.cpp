#include "host/edges/edge_gaussians_2d.hpp"
#include "tests/edges/edge_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <utility>

namespace e2egs::testing {
namespace {

using host::EdgePoint;
using host::ScalarMap;

constexpr double kDeg = std::numbers::pi / 180.0;

// Axial angle between two directions, radians in [0, pi/2].
double axial_difference(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized()))));
}

// A one-pixel-wide digital line through the middle of a 160 x 160 image with normal angle phi.
ScalarMap line_map(double phi) {
  ScalarMap m(160, 160);
  const Eigen::Vector2d c(80.3, 79.6), t(-std::sin(phi), std::cos(phi));
  draw_segment(m, c - 70 * t, c + 70 * t);
  return m;
}

// Points on a straight edge at sub-pixel positions (spacing 1 px, +-0.05 px of seeded jitter
// across it): every PCA normal (k = 8) within 1 degree, for several angles.
TEST(EdgeGaussians2D, PcaNormalOfAStraightEdgeWithinOneDegree) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  for (double deg : {0.0, 10.0, 17.0, 30.0, 45.0, 60.0, 73.0, 90.0, 120.0, 135.0, 163.0}) {
    const double phi = deg * kDeg;
    const Eigen::Vector2d c(80.3, 79.6), n(std::cos(phi), std::sin(phi)), t(-n.y(), n.x());
    std::vector<Eigen::Vector2d> pixels;
    for (int i = -60; i <= 60; ++i) pixels.push_back(c + i * t + jitter(rng) * n);
    double worst = 0.0;
    for (const EdgePoint& p : host::estimate_edge_normals(pixels, 8)) {
      worst = std::max(worst, axial_difference(p.normal, n));
      EXPECT_NEAR(p.normal.dot(p.tangent), 0.0, 1e-12);
      EXPECT_NEAR(p.normal.norm(), 1.0, 1e-12);
      const double a = std::atan2(p.normal.y(), p.normal.x());
      EXPECT_TRUE(a >= 0.0 && a < std::numbers::pi) << a;  // canonical axial sign
    }
    EXPECT_LT(worst, 1.0 * kDeg) << deg;
  }
}

// The same edge rasterised to pixel centres, as an edge map gives it: the staircase limits single
// points (nine pixels at k = 8 are off by up to ~3.3 degrees at 10 degrees, measured), the mean
// over points stays near 1 degree, k = 16 halves it, and the per-tile mean normal of the quadtree
// is within 1 degree wherever a tile holds 10 points or more.
TEST(EdgeGaussians2D, PcaNormalOfARasterisedEdge) {
  for (double deg : {0.0, 10.0, 17.0, 30.0, 45.0, 60.0, 73.0, 90.0, 120.0, 135.0, 163.0}) {
    const double phi = deg * kDeg;
    const Eigen::Vector2d truth(std::cos(phi), std::sin(phi));
    const auto pixels = host::edge_pixels(line_map(phi), 0.5);
    ASSERT_GE(pixels.size(), 100u) << deg;
    for (uint32_t k : {8u, 16u}) {
      double worst = 0.0, sum = 0.0;
      const auto points = host::estimate_edge_normals(pixels, k);
      for (const EdgePoint& p : points) {
        const double e = axial_difference(p.normal, truth);
        worst = std::max(worst, e);
        sum += e;
      }
      EXPECT_LT(sum / points.size(), (k == 8 ? 1.25 : 0.6) * kDeg) << deg << " k " << k;
      EXPECT_LT(worst, (k == 8 ? 3.5 : 1.25) * kDeg) << deg << " k " << k;
      if (k != 8) continue;
      for (const auto& g : host::fit_edge_gaussians(points, 160, 160))
        if (g.points >= 10) { EXPECT_LT(axial_difference(g.normal, truth), 1.0 * kDeg) << deg; }
    }
  }
}

TEST(EdgeGaussians2D, AxialStatistics) {
  // +-delta around 0 written as delta and pi - delta: the same axis, a small spread.
  const double delta = 0.05;
  const double angles[] = {delta, std::numbers::pi - delta};
  const auto s = host::axial_statistics(angles);
  EXPECT_NEAR(std::min(s.mean, std::numbers::pi - s.mean), 0.0, 1e-12);
  EXPECT_NEAR(s.deviation, 0.5 * std::sqrt(-2.0 * std::log(std::cos(2 * delta))), 1e-12);
  EXPECT_NEAR(s.deviation, delta, 1e-3);  // ~ the linear std for small spreads
  const double crossed[] = {0.0, std::numbers::pi / 2};  // R = 0 up to rounding
  EXPECT_TRUE(std::isinf(host::axial_statistics(crossed).deviation));
  const double three[] = {0.0, std::numbers::pi / 2, 0.0};  // R = 1/3
  EXPECT_NEAR(host::axial_statistics(three).deviation, 0.5 * std::sqrt(2.0 * std::log(3.0)), 1e-12);
  const double same[] = {1.0, 1.0, 1.0};
  EXPECT_NEAR(host::axial_statistics(same).deviation, 0.0, 1e-7);
  EXPECT_NEAR(host::axial_statistics(same).mean, 1.0, 1e-12);
}

// Tiles a straight line passes through each give one level-0 Gaussian along the line.
TEST(EdgeGaussians2D, StraightLineGivesOneGaussianPerTile) {
  for (double deg : {0.0, 30.0, 45.0, 100.0}) {
    const double phi = deg * kDeg;
    const auto points = host::estimate_edge_normals(host::edge_pixels(line_map(phi), 0.5), 8);
    const auto gaussians = host::fit_edge_gaussians(points, 160, 160);
    std::set<std::pair<uint32_t, uint32_t>> tiles;
    for (const EdgePoint& p : points) tiles.insert({uint32_t(p.position.x()) / 32, uint32_t(p.position.y()) / 32});
    EXPECT_EQ(gaussians.size(), tiles.size()) << deg;
    size_t total = 0;
    for (const auto& g : gaussians) {
      EXPECT_EQ(g.level, 0u) << deg;
      EXPECT_EQ(g.tile_width, 32u);
      EXPECT_LT(g.angle_std, 10.0 * kDeg);
      EXPECT_LT(axial_difference(g.normal, {std::cos(phi), std::sin(phi)}), 1.5 * kDeg) << deg;
      // Thin across the line (the pixel footprint plus staircase), long along it.
      EXPECT_LT(g.sigma_normal, 0.6) << deg;
      if (g.points >= 20) { EXPECT_GT(g.sigma_tangent, 0.7 * g.points / std::sqrt(12.0)) << deg; }  // ~ length / sqrt 12
      total += g.points;
    }
    EXPECT_EQ(total, points.size());
  }
}

// An L whose corner sits inside the first tile: that tile mixes two orientations 90 degrees
// apart and splits; the tiles holding one arm each do not.
TEST(EdgeGaussians2D, LShapedCornerSplitsItsTile) {
  ScalarMap m(96, 64);
  draw_segment(m, {12, 12}, {12, 60});  // vertical arm
  draw_segment(m, {12, 12}, {90, 12});  // horizontal arm
  const auto points = host::estimate_edge_normals(host::edge_pixels(m, 0.5), 8);
  const auto gaussians = host::fit_edge_gaussians(points, 96, 64);
  size_t corner_tile = 0;
  for (const auto& g : gaussians) {
    const bool in_corner_tile = g.tile_x < 32 && g.tile_y < 32;
    if (in_corner_tile) {
      ++corner_tile;
      EXPECT_GT(g.level, 0u);
      EXPECT_LE(g.level, 3u);
      EXPECT_GE(g.tile_width, 4u);  // 32 / 2^D
    } else {
      EXPECT_EQ(g.level, 0u) << g.tile_x << "," << g.tile_y;
    }
  }
  EXPECT_GE(corner_tile, 3u);  // at least the two arms and the corner itself
  // Tiles (1, 0), (2, 0) hold the horizontal arm, (0, 1) the vertical one: one Gaussian each.
  EXPECT_EQ(gaussians.size() - corner_tile, 3u);
}

TEST(EdgeGaussians2D, OnePointTilesAndEdgeCases) {
  // Two lone points in different tiles: one Gaussian each with the pixel-footprint extent.
  const std::vector<Eigen::Vector2d> pixels{{3, 4}, {40, 9}};
  const auto points = host::estimate_edge_normals(pixels, 8);
  ASSERT_EQ(points.size(), 2u);
  const auto gaussians = host::fit_edge_gaussians(points, 64, 32);
  ASSERT_EQ(gaussians.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(gaussians[i].points, 1u);
    EXPECT_EQ(gaussians[i].mean, pixels[i]);
    EXPECT_DOUBLE_EQ(gaussians[i].sigma_normal, std::sqrt(1.0 / 12.0));
    EXPECT_DOUBLE_EQ(gaussians[i].sigma_tangent, std::sqrt(1.0 / 12.0));
    EXPECT_EQ(gaussians[i].angle_std, 0.0);
  }
  // A single point alone: the documented default direction.
  const auto lone = host::estimate_edge_normals(std::vector<Eigen::Vector2d>{{5, 5}}, 8);
  EXPECT_EQ(lone[0].tangent, Eigen::Vector2d(1, 0));
  EXPECT_EQ(lone[0].normal, Eigen::Vector2d(0, 1));
  EXPECT_TRUE(host::estimate_edge_normals({}, 8).empty());
  EXPECT_TRUE(host::fit_edge_gaussians({}, 64, 32).empty());
  // Partial border tiles: a 40 x 40 image has 2 x 2 tiles, the far ones 8 px wide.
  const auto border = host::fit_edge_gaussians(host::estimate_edge_normals(std::vector<Eigen::Vector2d>{{37, 38}}, 8), 40, 40);
  ASSERT_EQ(border.size(), 1u);
  EXPECT_EQ(border[0].tile_width, 8u);
  EXPECT_EQ(border[0].tile_height, 8u);
  EXPECT_THROW(host::fit_edge_gaussians(points, 64, 32, {0, 0.1, 3}), std::invalid_argument);
  // Edge pixels are strictly above the threshold.
  ScalarMap m(3, 1);
  m.values = {0.5, 0.51, 1.0};
  EXPECT_EQ(host::edge_pixels(m, 0.5).size(), 2u);
}

}  // namespace
}  // namespace e2egs::testing
