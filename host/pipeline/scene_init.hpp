#pragma once
// The Gaussians a reconstruction starts from and adds: conversions from the edge-guided
// initialisation (host/edges/edge_init.hpp), IncEventGS's random cube, and the Gaussians inserted
// where a new chunk shows what the scene does not yet cover.

#include "host/edges/edge_init.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "shaders/splat/splat_shared.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace e2egs::host::pipeline {

std::vector<shared::GaussianParams> to_params(const GaussianInit& init);

// IncEventGS's random initialisation: `count` isotropic Gaussians uniform in the world cube
// [-extent, extent]^3, each of scale half the mean spacing (2 extent / count^(1/3)) / 2, opacity
// `opacity`, grey (f_dc 0). Deterministic in `seed`.
std::vector<shared::GaussianParams> random_cube(uint32_t count, double extent, double opacity, uint64_t seed);

// A depth image of a view: camera z per pixel, row-major; <= 0 or not finite where unknown.
struct DepthImage {
  uint32_t width = 0, height = 0;
  std::vector<float> depth;
};

// For the depth oracle and the event depth (init.groundtruth_depth, init.event_depth,
// mapping.event_depth_chunks): every Gaussian in front of the camera T_cw (world to camera) whose
// mean projects into a pixel of known depth slides along its ray to that depth, its scales
// multiplied by the same ratio, so that its footprint in that view does not change. Returns how
// many moved. The camera's size must be the image's.
size_t place_at_depth(std::vector<shared::GaussianParams>& gaussians, const PinholeCamera& camera,
                      const DepthImage& depth, const Eigen::Isometry3d& T_cw = Eigen::Isometry3d::Identity());

// The median of the known depths (> 0 and finite) within `radius` pixels (a box) of pixel (x, y),
// the box doubled until it holds one or covers the image; the whole image's median for radius 0;
// 0 when the image has no known depth. For new Gaussians (mapping.new_depth_radius).
double median_depth_near(const DepthImage& depth, uint32_t x, uint32_t y, uint32_t radius);

// Scene scale for the learning rates and densification limits: the median camera depth of the
// Gaussians seen from T_cw (those in front of it), 1 when none is.
double median_depth(const std::vector<shared::GaussianParams>& gaussians, const Eigen::Isometry3d& T_cw);

}  // namespace e2egs::host::pipeline
