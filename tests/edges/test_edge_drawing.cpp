// The inspection pictures of the edge-guided initialisation (host/edges/edge_drawing.hpp): drawn
// pixels checked against the geometry they stand for, computed here from the drawn objects' own
// fields rather than through the drawing code.

#include "host/edges/edge_drawing.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::Canvas;
using host::Rgb;

bool is(const Rgb& a, const Rgb& b) { return a == b; }
const Rgb kBlack{0, 0, 0};

// Distance from point p to segment a-b.
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double s = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p - (a + s * d)).norm();
}

TEST(EdgeDrawing, CanvasGeometryAndScale) {
  const Canvas c({10, 6}, 4);
  EXPECT_EQ(c.width, 40u);
  EXPECT_EQ(c.height, 24u);
  // Sensor pixel 3 covers canvas pixels 12..15; its centre sits between canvas pixels 13 and 14.
  EXPECT_DOUBLE_EQ(c.to_canvas({3.0, 0.0}).x(), 13.5);
  EXPECT_DOUBLE_EQ(c.to_sensor(12, 0).x(), 2.625);
  EXPECT_DOUBLE_EQ(c.to_sensor(15, 0).x(), 3.375);
  EXPECT_EQ(host::inspection_scale({160, 120}), 4u);
  EXPECT_EQ(host::inspection_scale({346, 260}), 2u);
  EXPECT_EQ(host::inspection_scale({768, 480}), 1u);
  EXPECT_EQ(host::inspection_scale({20, 10}), 8u);  // capped
  EXPECT_THROW(Canvas({4, 4}, 0), std::invalid_argument);
}

// The 2-sigma ellipse of a tilted 2D edge Gaussian: every drawn pixel lies on the contour (its
// Mahalanobis distance, from the covariance built here from normal and sigmas, is 2 up to the
// pixel's own size), the stroke is closed, and its length is the ellipse's perimeter.
TEST(EdgeDrawing, EllipsePixelsLieOnTheGaussiansContour) {
  for (double deg : {0.0, 30.0, 90.0, 137.0}) {
    host::EdgeGaussian2D g;
    g.mean = {20.3, 15.7};
    const double phi = deg * std::numbers::pi / 180.0;
    g.normal = {std::cos(phi), std::sin(phi)};
    g.tangent = {g.normal.y(), -g.normal.x()};
    g.sigma_tangent = 5.0;
    g.sigma_normal = 1.2;
    g.level = 2;
    Canvas c({48, 32}, 4);
    host::draw_edge_gaussians(c, std::span(&g, 1), 2.0, 0.0);
    const Eigen::Matrix2d cov = g.sigma_tangent * g.sigma_tangent * g.tangent * g.tangent.transpose() +
                                g.sigma_normal * g.sigma_normal * g.normal * g.normal.transpose();
    const Eigen::Matrix2d inverse = cov.inverse();
    // A canvas pixel centre is within sqrt(2)/2 canvas px of the contour sample that filled it;
    // the Mahalanobis distance changes by at most 1 / sigma_min per sensor pixel.
    const double tolerance = (std::sqrt(0.5) / c.scale) / g.sigma_normal;
    size_t ellipse = 0, white = 0;
    for (uint32_t j = 0; j < c.height; ++j)
      for (uint32_t i = 0; i < c.width; ++i) {
        const Rgb colour = c.at(i, j);
        if (is(colour, kBlack)) continue;
        const Eigen::Vector2d d = c.to_sensor(i, j) - g.mean;
        if (is(colour, host::level_colour(2))) {
          ++ellipse;
          EXPECT_NEAR(std::sqrt(d.dot(inverse * d)), 2.0, tolerance) << deg << " at " << i << "," << j;
          int neighbours = 0;
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di)
              if ((di || dj) && is(c.at(i + di, j + dj), host::level_colour(2))) ++neighbours;
          EXPECT_GE(neighbours, 2) << "stroke broken at " << i << "," << j;
        } else {
          ++white;  // the centre dot, 3 x 3 canvas pixels around the mean
          EXPECT_LE(d.cwiseAbs().maxCoeff(), 1.5 / c.scale + 1e-9) << deg;
        }
      }
    // Ramanujan's perimeter of the 2-sigma ellipse in canvas pixels: a stroke through the pixels
    // the curve crosses takes between 1/sqrt(2) and sqrt(2) pixels per unit length.
    const double a = 2 * g.sigma_tangent * c.scale, b = 2 * g.sigma_normal * c.scale;
    const double perimeter = std::numbers::pi * (3 * (a + b) - std::sqrt((3 * a + b) * (a + 3 * b)));
    EXPECT_GE(double(ellipse), perimeter / std::sqrt(2.0)) << deg;
    EXPECT_LE(double(ellipse), 1.5 * perimeter) << deg;
    EXPECT_EQ(white, 9u) << deg;
  }
}

TEST(EdgeDrawing, EventMapBackgroundAndRectangle) {
  std::vector<float> e(8 * 4, 0.0f);
  e[1 * 8 + 2] = -0.75f;  // the only event: the 99th percentile of |E|, full brightness
  Canvas c = host::event_map_canvas({8, 4}, e, 2);
  EXPECT_EQ(c.width, 16u);
  EXPECT_FLOAT_EQ(c.at(4, 2)[0], 0.5f);
  EXPECT_FLOAT_EQ(c.at(5, 3)[1], 0.5f);
  EXPECT_FLOAT_EQ(c.at(0, 0)[2], 0.08f);
  EXPECT_FLOAT_EQ(c.at(6, 2)[0], 0.08f);
  EXPECT_THROW(host::event_map_canvas({8, 4}, std::vector<float>(5), 2), std::invalid_argument);

  Canvas r({8, 4}, 2);
  r.rectangle(1, 1, 3, 2, {1, 1, 1});  // canvas pixels [2, 8) x [2, 6): a 6 x 4 rim
  size_t drawn = 0;
  for (uint32_t j = 0; j < r.height; ++j)
    for (uint32_t i = 0; i < r.width; ++i) {
      const bool rim = (i == 2 || i == 7 || j == 2 || j == 5) && i >= 2 && i <= 7 && j >= 2 && j <= 5;
      EXPECT_EQ(!is(r.at(i, j), kBlack), rim) << i << "," << j;
      drawn += rim;
    }
  EXPECT_EQ(drawn, 16u);
}

// Edge points fill their sensor pixel; a normal runs from its point along the normal, one per
// spacing cell.
TEST(EdgeDrawing, PointsAndNormals) {
  std::vector<host::EdgePoint> points(3);
  const Eigen::Vector2d n(std::cos(0.4), std::sin(0.4));
  points[0] = {{5.0, 6.0}, {n.y(), -n.x()}, n};
  points[1] = {{6.0, 6.0}, {n.y(), -n.x()}, n};  // same 4 x 4 cell: no normal of its own
  points[2] = {{13.0, 2.0}, {0.0, -1.0}, {1.0, 0.0}};
  Canvas c({20, 12}, 4);
  host::draw_edge_points(c, points, 4.0, 4);
  const Rgb yellow{1.0f, 0.9f, 0.1f};
  for (uint32_t j = 0; j < c.height; ++j)
    for (uint32_t i = 0; i < c.width; ++i) {
      const Eigen::Vector2d p = c.to_sensor(i, j);
      if (is(c.at(i, j), yellow)) {
        const double d0 = segment_distance(p, points[0].position, points[0].position + 4.0 * points[0].normal);
        const double d2 = segment_distance(p, points[2].position, points[2].position + 4.0 * points[2].normal);
        EXPECT_LE(std::min(d0, d2), std::sqrt(0.5) / c.scale + 1e-9) << i << "," << j;
        EXPECT_GT(segment_distance(p, points[1].position, points[1].position + 4.0 * n), 0.1) << i << "," << j;
      }
    }
  // Inside point 1's pixel block, below point 0's normal: the point colour.
  const Rgb block = c.at(6 * 4 + 3, 6 * 4 + 0);
  EXPECT_GT(block[1], 0.6f);
  EXPECT_LT(block[0], 0.2f);
}

}  // namespace
}  // namespace e2egs::testing
