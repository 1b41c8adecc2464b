#pragma once
// CPU double-precision reference ("oracle") of the differentiable Gaussian-splatting renderer:
// forward render and hand-derived backward pass. The GPU kernels are tested against it, so the
// conventions below are binding for them.
//
// Gaussian parameters are pre-activation, as in the 3DGS PLY:
//   mean mu (world), log_scale s, rotation q = (w, x, y, z) unnormalised, opacity_logit o, f_dc.
//   R = R(q / |q|), S = diag(exp s), Sigma = R S S^T R^T, opacity = sigmoid(o),
//   intensity c = max(0, 0.5 + kShC0 * f_dc)  (grayscale SH DC band).
// Camera: pinhole fx, fy, cx, cy, width x height, OpenCV axes (x right, y down, z forward).
//   INTEGER PIXEL COORDINATES ARE PIXEL CENTRES: pixel (i, j) is evaluated at (u, v) = (i, j);
//   images are indexed image(j, i) (row v, column u).
// Pose: world-to-camera T_cw, p_c = R_cw mu + t_cw. Pose gradients are for the LEFT perturbation
//   T_cw <- Exp(delta) T_cw, delta = [rho; theta]: dp_c/drho = I, dp_c/dtheta = -[p_c]x.
// Projection: culled when z = p_c.z < kNearPlane (or anything is non-finite).
//   (tx, ty) = (clamp(x/z, +-1.3 lim_x) z, clamp(y/z, +-1.3 lim_y) z),
//   lim_x = max(cx + 0.5, width - 0.5 - cx) / fx (to the outer pixel edge), lim_y likewise;
//   J = [fx/z, 0, -fx tx/z^2; 0, fy/z, -fy ty/z^2], Sigma2D = J R_cw Sigma R_cw^T J^T + 0.3 I,
//   culled when det(Sigma2D) <= 0; conic = Sigma2D^-1 stored as (a, b, c) = [a b; b c];
//   mean2D = (fx x/z + cx, fy y/z + cy) (unclamped); depth key = z.
//   radius = ceil(sqrt(2 ln(255 opacity)) sqrt(lambda_max(Sigma2D))), 0 when opacity <= 1/255:
//   outside it alpha < 1/255, so a GPU that drops a Gaussian from tiles beyond its radius renders
//   the same image as this per-pixel loop at alpha_threshold = 1/255. The radius is reported
//   only; it does not cull here.
// Rasterisation (per pixel, every Gaussian): sorted by z ascending, stable by index.
//   d = pixel - mean2D, power = -0.5 d^T conic d, skipped if power > 0;
//   alpha = min(0.99, opacity exp(power)), skipped if alpha < alpha_threshold;
//   T starts at 1; test_T = T (1 - alpha); if test_T < 1e-4 the pixel stops WITHOUT this Gaussian;
//   else C += c alpha T, D += z alpha T, T = test_T.
//   Outputs: intensity I = C + T background, alpha A = 1 - T, depth D, expected depth D / A (0
//   where A = 0).
// Gradient conventions (the GPU exposes the same intermediates):
//   - Exact derivatives of the function above, so that central differences verify them. Where the
//     function clamps, the clamped branch has zero derivative in the clamped variable:
//     alpha = 0.99 (no gradient to opacity or the Gaussian's 2D shape), c = 0 (none to f_dc), and
//     the tangent clamp (dtx/dx = 0 outside the limit, as in 3DGS). NOTE: outside the limit
//     tx = +-1.3 lim_x z still depends on z, and this reference keeps dtx/dz = tx/z; 3DGS drops
//     it (and 3DGS also keeps the opacity gradient at the 0.99 clamp). Inside the limits and below
//     the clamp the two agree.
//   - dL/dconic is for the three parameters (a, b, c), b appearing in both off-diagonal entries.
//     3DGS's dL_dconic2D.y is half of this b component.
//   - dL/dmean2D is in pixels; dL/dopacity, dL/dintensity are for the activated values; dL/ddepth
//     is for the depth key z (through the depth output only; z also enters via mean2D and conic,
//     which is accounted for in the camera-point gradient).
// Culled Gaussians get zero gradients. NaN or Inf in a Gaussian culls that Gaussian.
//
// Straightforward rather than fast: O(pixels * Gaussians) for both passes.

#include "host/geometry/se3.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace e2egs::reference {

using host::Vector6d;
using Image = Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // (row v, column u)

constexpr double kShC0 = 0.28209479177387814;  // Y_0^0 = 1 / (2 sqrt(pi))
constexpr double kNearPlane = 0.01;
constexpr double kTangentClampFactor = 1.3;
constexpr double kCovarianceDilation = 0.3;  // added to Sigma2D's diagonal (anti-aliasing)
constexpr double kMaxAlpha = 0.99;
constexpr double kMinTransmittance = 1e-4;
constexpr double kDefaultAlphaThreshold = 1.0 / 255.0;

struct Gaussian {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d log_scale = Eigen::Vector3d::Zero();
  Eigen::Vector4d rotation = Eigen::Vector4d(1, 0, 0, 0);  // (w, x, y, z), any non-zero norm
  double opacity_logit = 0.0;
  double f_dc = 0.0;
};
// Gradients use the same layout, one field per parameter.
using GaussianGradient = Gaussian;

struct Camera {
  double fx = 1, fy = 1, cx = 0, cy = 0;
  int width = 0, height = 0;
};

struct RenderOptions {
  double background = 0.0;  // grayscale intensity behind every Gaussian
  double alpha_threshold = kDefaultAlphaThreshold;  // tests set 0 for a smooth function
};

// Per-Gaussian projection, for comparison with the GPU's preprocessing pass.
struct Projected {
  bool culled = true;
  Eigen::Vector3d camera_point = Eigen::Vector3d::Zero();  // p_c
  Eigen::Vector2d mean2d = Eigen::Vector2d::Zero();         // pixels
  Eigen::Matrix2d cov2d = Eigen::Matrix2d::Zero();          // Sigma2D, dilation included
  Eigen::Vector3d conic = Eigen::Vector3d::Zero();          // (a, b, c) of Sigma2D^-1
  double depth = 0;                                         // z
  int radius = 0;                                           // pixels
  double opacity = 0;                                       // sigmoid(o)
  double intensity = 0;                                     // max(0, 0.5 + kShC0 f_dc)
};

struct RenderResult {
  Image intensity, alpha, depth, expected_depth;
  Image transmittance;  // final T per pixel
  // Per pixel: how many entries of `order` the traversal visited (all of them unless it stopped
  // at T < 1e-4), and whether it stopped early.
  Eigen::Array<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> visited, stopped_early;
  std::vector<Projected> projected;  // one per input Gaussian
  std::vector<int> order;            // non-culled Gaussian indices, z ascending (stable)
};

// Upstream gradients per pixel; an empty (0 x 0) image means zero.
struct PixelGradients {
  Image intensity, alpha, depth;
};

// Gradients for the 2D intermediates (the GPU exposes them too).
struct ProjectedGradient {
  Eigen::Vector2d mean2d = Eigen::Vector2d::Zero();
  Eigen::Vector3d conic = Eigen::Vector3d::Zero();
  double opacity = 0;
  double intensity = 0;
  double depth = 0;  // through the depth output only
  Eigen::Vector3d camera_point = Eigen::Vector3d::Zero();  // total dL/dp_c
  Eigen::Matrix3d camera_covariance = Eigen::Matrix3d::Zero();  // dL/d(R_cw Sigma R_cw^T), symmetric
};

struct RenderGradients {
  std::vector<GaussianGradient> gaussians;
  std::vector<ProjectedGradient> projected;
  Vector6d pose = Vector6d::Zero();  // left perturbation of T_cw
};

// Activations, shared by the oracle's tests.
double sigmoid(double x);
double intensity_from_dc(double f_dc);
Eigen::Matrix3d rotation_from_quaternion_wxyz(const Eigen::Vector4d& q);  // normalises; q != 0

Projected project(const Gaussian& g, const Camera& camera, const Eigen::Isometry3d& T_cw);

RenderResult render(const std::vector<Gaussian>& gaussians, const Camera& camera, const Eigen::Isometry3d& T_cw,
                    const RenderOptions& options);
// render() is project() on every Gaussian followed by this. Only `culled`, mean2d, conic, depth,
// opacity and intensity are read, so tests can perturb the 2D intermediates directly.
RenderResult rasterize(std::vector<Projected> projected, const Camera& camera, const RenderOptions& options);
// The rasteriser's backward alone: gradients for the 2D intermediates (camera_point and
// camera_covariance stay zero).
std::vector<ProjectedGradient> rasterize_backward(const Camera& camera, const RenderOptions& options,
                                                  const RenderResult& forward, const PixelGradients& upstream);

// Backward of render(); `forward` must be render()'s result for the same arguments.
RenderGradients render_backward(const std::vector<Gaussian>& gaussians, const Camera& camera,
                                const Eigen::Isometry3d& T_cw, const RenderOptions& options,
                                const RenderResult& forward, const PixelGradients& upstream);

}  // namespace e2egs::reference
