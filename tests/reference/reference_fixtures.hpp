#pragma once
// Shared by the oracle's tests: small random scenes and a central finite-difference checker.

#include "tests/reference/splat_reference.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace e2egs::testing {

// 12 x 10 pixels, principal point off the centre so that lim_x != lim_y and no symmetry hides
// a swapped axis.
inline reference::Camera small_camera() { return {12.0, 11.0, 5.7, 4.3, 12, 10}; }

inline Eigen::Isometry3d random_pose(std::mt19937& rng, double angle = 0.6, double shift = 1.0) {
  std::normal_distribution<double> n;
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return host::make_pose(host::so3_exp(angle * axis), shift * Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

// `count` overlapping Gaussians, 2 to 4 units in front of the camera at T_cw, centres well inside
// the image (far from the tangent clamp), footprints of 1 to 3 px standard deviation, opacities
// in [0.25, 0.7] and intensities in [0.2, 0.9]: smooth when alpha_threshold = 0 (no alpha or
// intensity clamp; with at most 8 layers of opacity <= 0.7, T >= 0.3^8 > 1e-5, and tests check
// that no pixel stopped early).
inline std::vector<reference::Gaussian> random_scene(std::mt19937& rng, int count, const reference::Camera& cam,
                                                     const Eigen::Isometry3d& T_cw) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n;
  std::vector<reference::Gaussian> scene;
  for (int k = 0; k < count; ++k) {
    const double z = 2.0 + 2.0 * u01(rng);
    const double u = 2.5 + (cam.width - 5.0) * u01(rng), v = 2.5 + (cam.height - 5.0) * u01(rng);
    const Eigen::Vector3d p_c(z * (u - cam.cx) / cam.fx, z * (v - cam.cy) / cam.fy, z);
    reference::Gaussian g;
    g.mean = T_cw.inverse(Eigen::Isometry) * p_c;
    const double footprint = 1.0 + 2.0 * u01(rng);  // pixels
    for (int a = 0; a < 3; ++a) g.log_scale[a] = std::log(footprint * z / cam.fx) + 0.3 * n(rng);
    g.rotation = Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng)) * (0.5 + u01(rng));  // not unit on purpose
    const double opacity = 0.25 + 0.45 * u01(rng);
    g.opacity_logit = std::log(opacity / (1.0 - opacity));
    g.f_dc = (0.2 + 0.7 * u01(rng) - 0.5) / reference::kShC0;
    scene.push_back(g);
  }
  return scene;
}

// Every scalar parameter of a scene and a readable name for it.
struct Parameter {
  double* value;
  std::string name;
};

inline std::vector<Parameter> parameters(std::vector<reference::Gaussian>& scene) {
  std::vector<Parameter> out;
  for (size_t k = 0; k < scene.size(); ++k) {
    const std::string g = "gaussian " + std::to_string(k) + " ";
    for (int a = 0; a < 3; ++a) out.push_back({&scene[k].mean[a], g + "mean " + std::to_string(a)});
    for (int a = 0; a < 3; ++a) out.push_back({&scene[k].log_scale[a], g + "log_scale " + std::to_string(a)});
    for (int a = 0; a < 4; ++a) out.push_back({&scene[k].rotation[a], g + "rotation " + std::to_string(a)});
    out.push_back({&scene[k].opacity_logit, g + "opacity_logit"});
    out.push_back({&scene[k].f_dc, g + "f_dc"});
  }
  return out;
}

// The analytic gradients in the same order as parameters().
inline std::vector<double> flatten(const std::vector<reference::GaussianGradient>& grads) {
  std::vector<double> out;
  for (const reference::GaussianGradient& g : grads) {
    for (int a = 0; a < 3; ++a) out.push_back(g.mean[a]);
    for (int a = 0; a < 3; ++a) out.push_back(g.log_scale[a]);
    for (int a = 0; a < 4; ++a) out.push_back(g.rotation[a]);
    out.push_back(g.opacity_logit);
    out.push_back(g.f_dc);
  }
  return out;
}

// Central differences with step 1e-6 relative (1e-6 absolute below 1). A derivative passes when
// |analytic - numeric| <= relative * max(|analytic|, |numeric|) + absolute.
struct Tolerance {
  double relative = 1e-5;
  double absolute = 1e-8;
};

inline double central_difference(const std::function<double()>& f, double& x) {
  const double saved = x;
  const double h = 1e-6 * std::max(1.0, std::abs(saved));
  x = saved + h;
  const double plus = f();
  x = saved - h;
  const double minus = f();
  x = saved;
  return (plus - minus) / (2.0 * h);
}

inline void expect_derivative(double analytic, double numeric, Tolerance tol, const std::string& what) {
  const double bound = tol.relative * std::max(std::abs(analytic), std::abs(numeric)) + tol.absolute;
  EXPECT_LE(std::abs(analytic - numeric), bound) << what << ": analytic " << analytic << ", numeric " << numeric;
}

// A left-perturbation derivative: f evaluated at Exp(+-h e_i) T.
inline host::Vector6d pose_difference(const std::function<double(const Eigen::Isometry3d&)>& f,
                                      const Eigen::Isometry3d& T) {
  host::Vector6d out;
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    const host::Vector6d d = h * host::Vector6d::Unit(i);
    out[i] = (f(host::perturb(d, T)) - f(host::perturb(-d, T))) / (2.0 * h);
  }
  return out;
}

}  // namespace e2egs::testing
