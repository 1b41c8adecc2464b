#include "host/pipeline/scene_init.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

namespace e2egs::host::pipeline {

std::vector<shared::GaussianParams> to_params(const GaussianInit& init) {
  std::vector<shared::GaussianParams> out(init.size());
  for (size_t i = 0; i < out.size(); ++i) {
    shared::GaussianParams& g = out[i];
    g.mean_x = init.means[3 * i], g.mean_y = init.means[3 * i + 1], g.mean_z = init.means[3 * i + 2];
    g.log_scale_x = init.log_scales[3 * i], g.log_scale_y = init.log_scales[3 * i + 1];
    g.log_scale_z = init.log_scales[3 * i + 2];
    g.rot_w = init.rotations[4 * i], g.rot_x = init.rotations[4 * i + 1];
    g.rot_y = init.rotations[4 * i + 2], g.rot_z = init.rotations[4 * i + 3];
    g.opacity_logit = init.opacity_logits[i];
    g.f_dc = init.f_dc[i];
  }
  return out;
}

std::vector<shared::GaussianParams> random_cube(uint32_t count, double extent, double opacity, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const double spacing = 2.0 * extent / std::cbrt(std::max<double>(1.0, count));
  const float log_scale = static_cast<float>(std::log(0.5 * spacing));
  const float logit = static_cast<float>(std::log(opacity / (1.0 - opacity)));
  std::vector<shared::GaussianParams> out(count);
  for (shared::GaussianParams& g : out) {
    g.mean_x = static_cast<float>(extent * (2.0 * uniform() - 1.0));
    g.mean_y = static_cast<float>(extent * (2.0 * uniform() - 1.0));
    g.mean_z = static_cast<float>(extent * (2.0 * uniform() - 1.0));
    g.log_scale_x = g.log_scale_y = g.log_scale_z = log_scale;
    g.rot_w = 1.0f, g.rot_x = g.rot_y = g.rot_z = 0.0f;
    g.opacity_logit = logit;
    g.f_dc = 0.0f;
  }
  return out;
}

size_t place_at_depth(std::vector<shared::GaussianParams>& gaussians, const PinholeCamera& camera,
                      const DepthImage& depth, const Eigen::Isometry3d& T_cw) {
  if (depth.width != camera.width || depth.height != camera.height || depth.depth.size() != camera.pixels())
    throw std::invalid_argument(fmt::format("depth image {}x{} ({} values) for a {}x{} camera", depth.width,
                                            depth.height, depth.depth.size(), camera.width, camera.height));
  const Eigen::Isometry3d T_wc = T_cw.inverse(Eigen::Isometry);
  size_t moved = 0;
  for (shared::GaussianParams& g : gaussians) {
    const Eigen::Vector3d X = T_cw * Eigen::Vector3d(g.mean_x, g.mean_y, g.mean_z);
    const double z = X.z();
    if (!(z > 0) || !std::isfinite(z)) continue;
    const double u = camera.fx * X.x() / z + camera.cx, v = camera.fy * X.y() / z + camera.cy;
    // Integer coordinates are pixel centres (as the rasteriser has them).
    if (!(u >= -0.5 && v >= -0.5 && u < camera.width - 0.5 && v < camera.height - 0.5)) continue;
    const double d = depth.depth[size_t(std::lround(v)) * camera.width + size_t(std::lround(u))];
    if (!(d > 0) || !std::isfinite(d)) continue;
    const double ratio = d / z;
    const Eigen::Vector3d placed = T_wc * (X * ratio);
    g.mean_x = float(placed.x()), g.mean_y = float(placed.y()), g.mean_z = float(placed.z());
    const float log_ratio = float(std::log(ratio));
    g.log_scale_x += log_ratio, g.log_scale_y += log_ratio, g.log_scale_z += log_ratio;
    ++moved;
  }
  return moved;
}

double median_depth(const std::vector<shared::GaussianParams>& gaussians, const Eigen::Isometry3d& T_cw) {
  std::vector<double> depths;
  for (const shared::GaussianParams& g : gaussians) {
    const double z = (T_cw * Eigen::Vector3d(g.mean_x, g.mean_y, g.mean_z)).z();
    if (z > 0 && std::isfinite(z)) depths.push_back(z);
  }
  if (depths.empty()) return 1.0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

double median_depth_near(const DepthImage& depth, uint32_t x, uint32_t y, uint32_t radius) {
  if (depth.width == 0 || depth.height == 0 || depth.depth.size() != size_t{depth.width} * depth.height) return 0.0;
  x = std::min(x, depth.width - 1), y = std::min(y, depth.height - 1);
  auto known = [](float d) { return d > 0.0f && std::isfinite(d); };
  std::vector<float> found;
  const uint32_t whole = std::max(depth.width, depth.height);
  for (uint32_t r = radius == 0 ? whole : radius;; r = std::min(whole, 2 * r)) {
    found.clear();
    const uint32_t x0 = x > r ? x - r : 0, y0 = y > r ? y - r : 0;
    const uint32_t x1 = std::min(depth.width - 1, x + r), y1 = std::min(depth.height - 1, y + r);
    for (uint32_t j = y0; j <= y1; ++j)
      for (uint32_t i = x0; i <= x1; ++i)
        if (const float d = depth.depth[size_t{j} * depth.width + i]; known(d)) found.push_back(d);
    if (!found.empty() || r >= whole) break;
  }
  if (found.empty()) return 0.0;
  std::nth_element(found.begin(), found.begin() + found.size() / 2, found.end());
  return found[found.size() / 2];
}

}  // namespace e2egs::host::pipeline
