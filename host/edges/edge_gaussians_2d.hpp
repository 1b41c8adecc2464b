#pragma once
// 2D edge Gaussians from an edge map (paper Sec. 3.3, first half): edge points, their PCA
// tangents and normals, and the recursive quadtree that groups points of one orientation.
//
// Orientations are axial: a normal n and -n are the same edge, so angles live modulo pi and are
// averaged as doubled angles (2 phi on the unit circle). For angles phi_i the mean resultant is
// z = mean(exp(2 i phi_i)), R = |z|; the mean axial angle is arg(z) / 2 and the circular standard
// deviation is sqrt(-2 ln R) / 2 (the circular std of the doubled angles, halved back). Two
// orientations 90 degrees apart in equal numbers give R = 0 (below 1e-12: rounding), an
// infinite std.

#include "host/edges/image_ops.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

struct EdgePoint {
  Eigen::Vector2d position;  // pixel centre (x = column, y = row)
  Eigen::Vector2d tangent;   // unit, principal direction of the neighbourhood
  Eigen::Vector2d normal;    // unit, tangent turned by +90 degrees; angle in [0, pi)
};

// Pixel centres with map > threshold, row-major.
std::vector<Eigen::Vector2d> edge_pixels(const ScalarMap& map, double threshold);

// PCA of each point with its k nearest other points (k-d tree, nanoflann; fewer when there are
// fewer points): the tangent is the covariance's major eigenvector, in closed form
// alpha = atan2(2 c_xy, c_xx - c_yy) / 2. The sign is fixed by putting the normal's angle in
// [0, pi). A lone point has no direction: it gets tangent (1, 0), normal (0, 1).
std::vector<EdgePoint> estimate_edge_normals(std::span<const Eigen::Vector2d> points, uint32_t k = 8);

// Mean axial angle (radians, in [0, pi)) and circular standard deviation (radians; +infinity
// when R = 0) of axial angles, see above. Empty input: {0, 0}.
struct AxialStatistics {
  double mean = 0.0;
  double deviation = 0.0;
};
AxialStatistics axial_statistics(std::span<const double> angles);

struct QuadtreeParams {
  uint32_t tile_size = 32;          // s, pixels, of the top-level tiles
  double max_angle_std = 0.17453292519943295;  // theta, radians (10 degrees)
  uint32_t max_depth = 3;           // D: top tiles are level 0, so the smallest are s / 2^D
};

struct EdgeGaussian2D {
  Eigen::Vector2d mean;      // centroid of the tile's points, pixels
  Eigen::Vector2d normal;    // unit, mean axial normal, angle in [0, pi)
  Eigen::Vector2d tangent;   // unit, normal turned by -90 degrees
  // Standard deviations along tangent and normal: sqrt(spread^2 + 1/12), the points' RMS offset
  // from the mean along the axis plus the variance of a unit pixel footprint, so a lone point or
  // a one-pixel-thin line still has a width of about 0.29 px rather than zero.
  double sigma_tangent = 0.0;
  double sigma_normal = 0.0;
  double angle_std = 0.0;    // radians, of the tile's normals
  uint32_t points = 0;
  uint32_t level = 0;        // quadtree depth of the tile that made it
  uint32_t tile_x = 0, tile_y = 0, tile_width = 0, tile_height = 0;
};

// The quadtree: tiles of s x s from the origin (the last row / column clipped to the image); a
// tile with points becomes one Gaussian when it has one point or its normals' std < theta; else
// it splits into four quadrants (ceil-half first; two when a side is 1 px) until level D, where
// it becomes one Gaussian regardless. Output order: tiles row-major, children TL, TR, BL, BR.
// Throws std::invalid_argument for a zero size or tile size, or a non-positive theta.
std::vector<EdgeGaussian2D> fit_edge_gaussians(std::span<const EdgePoint> points, uint32_t width, uint32_t height,
                                               const QuadtreeParams& params = {});

}  // namespace e2egs::host
