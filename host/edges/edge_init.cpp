#include "host/edges/edge_init.hpp"

#include "host/geometry/se3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

namespace e2egs::host {

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("edge-guided init: " + what); }

void check(const ScalarMap& map, const PinholeIntrinsics& K, const EdgeInitParams& p) {
  if (map.width == 0 || map.height == 0) fail("edge map size is zero");
  if (map.values.size() != map.pixels()) fail("edge map holds the wrong number of values");
  if (map.width != K.width || map.height != K.height)
    fail("edge map is " + std::to_string(map.width) + "x" + std::to_string(map.height) + ", intrinsics are " +
         std::to_string(K.width) + "x" + std::to_string(K.height));
  if (!(std::isfinite(K.fx) && std::isfinite(K.fy) && K.fx > 0 && K.fy > 0 && std::isfinite(K.cx) &&
        std::isfinite(K.cy)))
    fail("intrinsics need finite fx, fy > 0 and a finite principal point");
  if (!(p.depth_min > 0.0 && p.depth_max > p.depth_min && std::isfinite(p.depth_max)))
    fail("needs 0 < d_min < d_max < infinity");
  if (!(p.edge_ratio >= 0.0 && p.edge_ratio <= 1.0)) fail("r_edge must lie in [0, 1]");
  if (!(p.opacity > 0.0 && p.opacity < 1.0)) fail("opacity must lie in (0, 1)");
  if (p.neighbours == 0 || p.tile_size == 0) fail("k and the tile size must be >= 1");
  if (!(p.angle_threshold_deg > 0.0)) fail("theta must be > 0");
  if (!std::isfinite(p.edge_threshold)) fail("edge threshold must be finite");
}

double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

size_t uniform_index(std::mt19937_64& rng, size_t n) {
  const uint64_t limit = std::mt19937_64::max() - std::mt19937_64::max() % n;  // reject the ragged top
  uint64_t draw;
  do draw = rng(); while (draw >= limit);
  return size_t(draw % n);
}

class Writer {
 public:
  Writer(GaussianInit& out, const Eigen::Isometry3d& T, const EdgeInitParams& p)
      : out_(out), T_(T), logit_(float(std::log(p.opacity / (1.0 - p.opacity)))), dc_(float(p.dc)) {}

  void add(const Eigen::Vector3d& x_camera, const Eigen::Matrix3d& R_camera, const Eigen::Vector3d& scales,
           int32_t source) {
    const Eigen::Vector3d x = T_ * x_camera;
    const Eigen::Quaterniond q = quaternion_from_rotation(T_.linear() * R_camera);
    for (int c = 0; c < 3; ++c) {
      out_.means.push_back(float(x[c]));
      out_.log_scales.push_back(float(std::log(scales[c])));
    }
    for (double v : {q.w(), q.x(), q.y(), q.z()}) out_.rotations.push_back(float(v));
    out_.opacity_logits.push_back(logit_);
    out_.f_dc.push_back(dc_);
    out_.source.push_back(source);
    out_.depths.push_back(float(x_camera.z()));
  }

 private:
  GaussianInit& out_;
  Eigen::Isometry3d T_;
  float logit_, dc_;
};

// Number of depths for each 2D Gaussian: n_d each, one more for the `extra` with most points.
std::vector<size_t> allocate_depths(const std::vector<EdgeGaussian2D>& gaussians, size_t budget, size_t& n_d) {
  const size_t n_g = gaussians.size();
  n_d = budget / n_g;
  std::vector<size_t> depths(n_g, n_d);
  std::vector<size_t> order(n_g);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return gaussians[a].points > gaussians[b].points; });
  for (size_t i = 0; i < budget - n_d * n_g; ++i) ++depths[order[i]];
  return depths;
}

void add_edge_gaussian(Writer& writer, const EdgeGaussian2D& g, int32_t source, const PinholeIntrinsics& K,
                       double depth) {
  const Eigen::Vector3d ray((g.mean.x() - K.cx) / K.fx, (g.mean.y() - K.cy) / K.fy, 1.0);  // K^-1 [x, 1]
  const Eigen::Vector3d r = ray.normalized();
  const Eigen::Vector3d a(g.tangent.x() / K.fx, g.tangent.y() / K.fy, 0.0);
  const Eigen::Vector3d t3 = (a - a.dot(r) * r).normalized();
  const Eigen::Vector3d n3 = r.cross(t3);
  Eigen::Matrix3d R;
  R << t3, n3, r;
  // Pinhole Jacobian d pixel / d X at X = depth * ray (z = depth).
  const Eigen::Vector3d X = depth * ray;
  Eigen::Matrix<double, 2, 3> J;
  J << K.fx / depth, 0.0, -K.fx * X.x() / (depth * depth), 0.0, K.fy / depth, -K.fy * X.y() / (depth * depth);
  const double normal_scale = g.sigma_normal / (J * n3).norm();
  writer.add(X, R, Eigen::Vector3d(g.sigma_tangent / (J * t3).norm(), normal_scale, normal_scale), source);
}

}  // namespace

double sample_inverse_depth(std::mt19937_64& rng, double depth_min, double depth_max) {
  const double u = uniform01(rng);
  return 1.0 / (1.0 / depth_max + u * (1.0 / depth_min - 1.0 / depth_max));
}

double inverse_depth_cdf(double depth, double depth_min, double depth_max) {
  if (depth <= depth_min) return 0.0;
  if (depth >= depth_max) return 1.0;
  return (1.0 / depth_min - 1.0 / depth) / (1.0 / depth_min - 1.0 / depth_max);
}

GaussianInit edge_guided_init(const ScalarMap& edge_map, const PinholeIntrinsics& K,
                              const Eigen::Isometry3d& T_world_camera, const EdgeInitParams& p) {
  check(edge_map, K, p);
  GaussianInit out;
  const std::vector<Eigen::Vector2d> pixels = edge_pixels(edge_map, p.edge_threshold);
  out.points = estimate_edge_normals(pixels, p.neighbours);
  const QuadtreeParams quadtree{p.tile_size, p.angle_threshold_deg * std::numbers::pi / 180.0, p.max_depth};
  out.edge_gaussians = fit_edge_gaussians(out.points, edge_map.width, edge_map.height, quadtree);
  out.no_edges = out.edge_gaussians.empty();
  out.edge_budget = static_cast<size_t>(std::floor(p.edge_ratio * p.total));
  out.edge_count = out.no_edges ? 0 : out.edge_budget;
  out.random_count = p.total - out.edge_count;

  const size_t n = p.total;
  out.means.reserve(3 * n);
  out.log_scales.reserve(3 * n);
  out.rotations.reserve(4 * n);
  Writer writer(out, T_world_camera, p);
  std::mt19937_64 rng(p.seed);

  if (out.edge_count > 0) {
    const std::vector<size_t> depths = allocate_depths(out.edge_gaussians, out.edge_count, out.depths_per_gaussian);
    for (size_t i = 0; i < out.edge_gaussians.size(); ++i)
      for (size_t j = 0; j < depths[i]; ++j)
        add_edge_gaussian(writer, out.edge_gaussians[i], int32_t(i), K,
                          sample_inverse_depth(rng, p.depth_min, p.depth_max));
  }

  if (out.random_count > 0) {
    std::vector<uint32_t> background;
    for (uint32_t i = 0; i < edge_map.pixels(); ++i)
      if (!(edge_map.values[i] > p.edge_threshold)) background.push_back(i);
    if (background.empty()) {  // every pixel is an edge pixel: draw from all of them
      background.resize(edge_map.pixels());
      std::iota(background.begin(), background.end(), 0u);
    }
    const double area = double(background.size()) / double(out.random_count);
    const double sigma_px = 0.5 * std::sqrt(area);
    const double f = std::sqrt(K.fx * K.fy);
    for (size_t i = 0; i < out.random_count; ++i) {
      const uint32_t pixel = background[uniform_index(rng, background.size())];
      const double u = pixel % edge_map.width + uniform01(rng) - 0.5;
      const double v = pixel / edge_map.width + uniform01(rng) - 0.5;
      const double d = sample_inverse_depth(rng, p.depth_min, p.depth_max);
      const Eigen::Vector3d x_camera = d * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      writer.add(x_camera, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(sigma_px * d / f), -1);
    }
  }
  return out;
}

}  // namespace e2egs::host
