#pragma once
// The synthetic workload of `e2egs bench splat` (and of the CPU-reference benchmark that gives its
// ratio): `count` Gaussians spread over the view of a pinhole camera at depths 2 to 6, footprints
// of 1.5 to 5 px standard deviation, opacities 0.2 to 0.9, intensities 0.1 to 0.9 — a dense
// mid-training 3DGS scene — and a camera pair 1 cm / 0.3 degrees apart for an event window.

#include "host/geometry/se3.hpp"
#include "shaders/splat/splat_shared.h"

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace e2egs::tools {

struct BenchCamera {
  float fx, fy, cx, cy;
  uint32_t width, height;
};

inline BenchCamera bench_camera(uint32_t width, uint32_t height) {
  const float f = 0.5f * static_cast<float>(width);  // 90 degrees horizontal field of view
  return {f, f, 0.5f * static_cast<float>(width) - 0.5f, 0.5f * static_cast<float>(height) - 0.5f, width, height};
}

inline std::vector<shared::GaussianParams> bench_scene(uint32_t count, const BenchCamera& camera, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> n;
  std::vector<shared::GaussianParams> scene(count);
  for (shared::GaussianParams& g : scene) {
    const float z = 2.0f + 4.0f * u(rng);
    const float px = u(rng) * static_cast<float>(camera.width), py = u(rng) * static_cast<float>(camera.height);
    g.mean_x = z * (px - camera.cx) / camera.fx;
    g.mean_y = z * (py - camera.cy) / camera.fy;
    g.mean_z = z;
    const float footprint = 1.5f + 3.5f * u(rng);
    const float log_scale = std::log(footprint * z / camera.fx);
    g.log_scale_x = log_scale + 0.3f * n(rng);
    g.log_scale_y = log_scale + 0.3f * n(rng);
    g.log_scale_z = log_scale + 0.3f * n(rng);
    g.rot_w = n(rng), g.rot_x = n(rng), g.rot_y = n(rng), g.rot_z = n(rng);
    const float opacity = 0.2f + 0.7f * u(rng);
    g.opacity_logit = std::log(opacity / (1.0f - opacity));
    g.f_dc = (0.1f + 0.8f * u(rng) - 0.5f) / static_cast<float>(SPLAT_SH_C0);
  }
  return scene;
}

// Window end poses (world-to-camera): identity and a small motion.
inline Eigen::Isometry3d bench_pose_end() {
  host::Vector6d xi;
  xi << 0.01, 0.002, 0.0, 0.0, 0.005, 0.0;
  return host::se3_exp(xi);
}

}  // namespace e2egs::tools
