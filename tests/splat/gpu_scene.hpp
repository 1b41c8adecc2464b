#pragma once
// Conversions between the oracle's double-precision scenes and the GPU's GaussianParams.

#include "shaders/splat/splat_shared.h"
#include "tests/reference/splat_reference.hpp"

#include <vector>

namespace e2egs::testing {

inline shared::GaussianParams to_gpu(const reference::Gaussian& g) {
  return {float(g.mean.x()), float(g.mean.y()), float(g.mean.z()), float(g.log_scale.x()), float(g.log_scale.y()),
          float(g.log_scale.z()), float(g.rotation[0]), float(g.rotation[1]), float(g.rotation[2]),
          float(g.rotation[3]), float(g.opacity_logit), float(g.f_dc)};
}

inline std::vector<shared::GaussianParams> to_gpu(const std::vector<reference::Gaussian>& scene) {
  std::vector<shared::GaussianParams> out;
  for (const auto& g : scene) out.push_back(to_gpu(g));
  return out;
}

// The scene the GPU actually sees (parameters rounded to float), for an exact comparison.
inline reference::Gaussian from_gpu(const shared::GaussianParams& g) {
  reference::Gaussian r;
  r.mean = {g.mean_x, g.mean_y, g.mean_z};
  r.log_scale = {g.log_scale_x, g.log_scale_y, g.log_scale_z};
  r.rotation = {g.rot_w, g.rot_x, g.rot_y, g.rot_z};
  r.opacity_logit = g.opacity_logit;
  r.f_dc = g.f_dc;
  return r;
}

// The scene the GPU actually sees (parameters rounded to float), so that the oracle differentiates
// the same function.
inline std::vector<reference::Gaussian> rounded(const std::vector<reference::Gaussian>& scene) {
  std::vector<reference::Gaussian> out;
  for (const auto& g : to_gpu(scene)) out.push_back(from_gpu(g));
  return out;
}

}  // namespace e2egs::testing
