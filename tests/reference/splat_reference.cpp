#include "tests/reference/splat_reference.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace e2egs::reference {
namespace {

// Everything the forward projection computes, kept so the backward can reuse it.
struct ProjectionDetail {
  Projected out;
  Eigen::Matrix3d W = Eigen::Matrix3d::Identity();  // R_cw
  Eigen::Vector4d qn = Eigen::Vector4d(1, 0, 0, 0);
  double qnorm = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // from the quaternion
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();  // R S
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Identity(), sigma_c = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
  double tx = 0, ty = 0;
  bool clamped_x = false, clamped_y = false;
};

double clamp_tangent(double ratio, double limit, bool& clamped) {
  clamped = ratio < -limit || ratio > limit;
  return std::clamp(ratio, -limit, limit);
}

ProjectionDetail project_detail(const Gaussian& g, const Camera& cam, const Eigen::Isometry3d& T_cw) {
  ProjectionDetail d;
  Projected& out = d.out;
  d.W = T_cw.linear();
  const Eigen::Vector3d p = d.W * g.mean + T_cw.translation();
  out.camera_point = p;
  out.depth = p.z();
  out.opacity = sigmoid(g.opacity_logit);
  out.intensity = intensity_from_dc(g.f_dc);
  // Written as !(z >= near) so that a NaN depth is culled too.
  if (!(p.z() >= kNearPlane) || !p.allFinite()) return d;
  d.qnorm = g.rotation.norm();
  if (!(d.qnorm > 0.0) || !std::isfinite(d.qnorm)) return d;
  d.qn = g.rotation / d.qnorm;
  d.R = rotation_from_quaternion_wxyz(g.rotation);
  d.scale = g.log_scale.array().exp();
  d.M = d.R * d.scale.asDiagonal();
  d.sigma = d.M * d.M.transpose();
  d.sigma_c = d.W * d.sigma * d.W.transpose();

  const double x = p.x(), y = p.y(), z = p.z();
  const double lim_x = kTangentClampFactor * std::max(cam.cx + 0.5, cam.width - 0.5 - cam.cx) / cam.fx;
  const double lim_y = kTangentClampFactor * std::max(cam.cy + 0.5, cam.height - 0.5 - cam.cy) / cam.fy;
  d.tx = clamp_tangent(x / z, lim_x, d.clamped_x) * z;
  d.ty = clamp_tangent(y / z, lim_y, d.clamped_y) * z;
  d.J << cam.fx / z, 0.0, -cam.fx * d.tx / (z * z),  //
      0.0, cam.fy / z, -cam.fy * d.ty / (z * z);

  out.cov2d = d.J * d.sigma_c * d.J.transpose() + kCovarianceDilation * Eigen::Matrix2d::Identity();
  const double a = out.cov2d(0, 0), b = out.cov2d(0, 1), c = out.cov2d(1, 1);
  const double det = a * c - b * b;
  if (!(det > 0.0)) return d;
  out.conic = Eigen::Vector3d(c / det, -b / det, a / det);
  out.mean2d = Eigen::Vector2d(cam.fx * x / z + cam.cx, cam.fy * y / z + cam.cy);
  const double mid = 0.5 * (a + c);
  const double lambda_max = mid + std::sqrt(std::max(0.0, mid * mid - det));
  const double log_range = std::log(255.0 * out.opacity);
  out.radius = log_range > 0.0 ? static_cast<int>(std::ceil(std::sqrt(2.0 * log_range) * std::sqrt(lambda_max))) : 0;
  out.culled = !(out.conic.allFinite() && out.mean2d.allFinite() && out.cov2d.allFinite() &&
                 std::isfinite(out.opacity) && std::isfinite(out.intensity) && std::isfinite(lambda_max));
  return d;
}

// One Gaussian at one pixel: the offset, the Gaussian falloff G = exp(power) and the unclamped
// alpha opacity * G. Returns false where the rasteriser skips it (power > 0 or alpha below the
// threshold); `alpha` is then the clamped value min(0.99, opacity * G).
struct Sample {
  double dx = 0, dy = 0, falloff = 0, raw_alpha = 0, alpha = 0;
};

bool sample(const Projected& pr, double u, double v, double alpha_threshold, Sample& s) {
  s.dx = u - pr.mean2d.x();
  s.dy = v - pr.mean2d.y();
  const double power =
      -0.5 * (pr.conic[0] * s.dx * s.dx + pr.conic[2] * s.dy * s.dy) - pr.conic[1] * s.dx * s.dy;
  if (power > 0.0) return false;
  s.falloff = std::exp(power);
  s.raw_alpha = pr.opacity * s.falloff;
  s.alpha = std::min(kMaxAlpha, s.raw_alpha);
  return !(s.alpha < alpha_threshold);
}

double pixel_or_zero(const Image& image, int j, int i) { return image.size() == 0 ? 0.0 : image(j, i); }

// d rotation(q / |q|) / d q, from dL/dR.
Eigen::Vector4d quaternion_gradient(const ProjectionDetail& d, const Eigen::Matrix3d& G) {
  const double w = d.qn[0], x = d.qn[1], y = d.qn[2], z = d.qn[3];
  Eigen::Vector4d gn;  // for the normalised quaternion; R's entries as in rotation_from_quaternion_wxyz
  gn[0] = 2.0 * (-z * G(0, 1) + y * G(0, 2) + z * G(1, 0) - x * G(1, 2) - y * G(2, 0) + x * G(2, 1));
  gn[1] = 2.0 * (y * G(0, 1) + z * G(0, 2) + y * G(1, 0) - 2.0 * x * G(1, 1) - w * G(1, 2) + z * G(2, 0) +
                 w * G(2, 1) - 2.0 * x * G(2, 2));
  gn[2] = 2.0 * (-2.0 * y * G(0, 0) + x * G(0, 1) + w * G(0, 2) + x * G(1, 0) + z * G(1, 2) - w * G(2, 0) +
                 z * G(2, 1) - 2.0 * y * G(2, 2));
  gn[3] = 2.0 * (-2.0 * z * G(0, 0) - w * G(0, 1) + x * G(0, 2) + w * G(1, 0) - 2.0 * z * G(1, 1) + y * G(1, 2) +
                 x * G(2, 0) + y * G(2, 1));
  // q / |q| has Jacobian (I - qn qn^T) / |q| (symmetric).
  return (gn - d.qn * d.qn.dot(gn)) / d.qnorm;
}

}  // namespace

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

double intensity_from_dc(double f_dc) { return std::max(0.0, 0.5 + kShC0 * f_dc); }

Eigen::Matrix3d rotation_from_quaternion_wxyz(const Eigen::Vector4d& q) {
  const Eigen::Vector4d n = q / q.norm();
  const double w = n[0], x = n[1], y = n[2], z = n[3];
  Eigen::Matrix3d R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

Projected project(const Gaussian& g, const Camera& camera, const Eigen::Isometry3d& T_cw) {
  return project_detail(g, camera, T_cw).out;
}

RenderResult render(const std::vector<Gaussian>& gaussians, const Camera& camera, const Eigen::Isometry3d& T_cw,
                    const RenderOptions& options) {
  std::vector<Projected> projected;
  projected.reserve(gaussians.size());
  for (const Gaussian& g : gaussians) projected.push_back(project(g, camera, T_cw));
  return rasterize(std::move(projected), camera, options);
}

RenderResult rasterize(std::vector<Projected> projected, const Camera& camera, const RenderOptions& options) {
  RenderResult r;
  const int H = camera.height, W = camera.width;
  r.intensity.setZero(H, W);
  r.alpha.setZero(H, W);
  r.depth.setZero(H, W);
  r.expected_depth.setZero(H, W);
  r.transmittance.setZero(H, W);
  r.visited.setZero(H, W);
  r.stopped_early.setZero(H, W);
  r.projected = std::move(projected);
  for (int n = 0; n < static_cast<int>(r.projected.size()); ++n) {
    if (!r.projected[n].culled) r.order.push_back(n);
  }
  // Depths of kept Gaussians are finite, so the comparison is a strict weak order.
  std::stable_sort(r.order.begin(), r.order.end(),
                   [&](int a, int b) { return r.projected[a].depth < r.projected[b].depth; });

  const int count = static_cast<int>(r.order.size());
  for (int j = 0; j < H; ++j) {
    for (int i = 0; i < W; ++i) {
      double T = 1.0, C = 0.0, D = 0.0;
      int visited = count;
      for (int k = 0; k < count; ++k) {
        const Projected& pr = r.projected[r.order[k]];
        Sample s;
        if (!sample(pr, i, j, options.alpha_threshold, s)) continue;
        const double test_T = T * (1.0 - s.alpha);
        if (test_T < kMinTransmittance) {
          visited = k;
          r.stopped_early(j, i) = 1;
          break;
        }
        C += pr.intensity * s.alpha * T;
        D += pr.depth * s.alpha * T;
        T = test_T;
      }
      r.visited(j, i) = visited;
      r.transmittance(j, i) = T;
      r.intensity(j, i) = C + T * options.background;
      r.alpha(j, i) = 1.0 - T;
      r.depth(j, i) = D;
      r.expected_depth(j, i) = r.alpha(j, i) > 0.0 ? D / r.alpha(j, i) : 0.0;
    }
  }
  return r;
}

std::vector<ProjectedGradient> rasterize_backward(const Camera& camera, const RenderOptions& options,
                                                  const RenderResult& forward, const PixelGradients& upstream) {
  std::vector<ProjectedGradient> out(forward.projected.size());

  // Pixels: reverse traversal. With S_I, S_D the contributions of the Gaussians behind k (and the
  // background for I), every later weight carries the factor (1 - alpha_k), so
  //   dI/dalpha_k = c_k T_k - S_I / (1 - alpha_k), dD/dalpha_k = z_k T_k - S_D / (1 - alpha_k),
  //   dA/dalpha_k = T_final / (1 - alpha_k), dI/dc_k = dD/dz_k = alpha_k T_k,
  // and T_k = T_{k+1} / (1 - alpha_k) recovers the transmittance front to back from the end.
  for (int j = 0; j < camera.height; ++j) {
    for (int i = 0; i < camera.width; ++i) {
      const double gI = pixel_or_zero(upstream.intensity, j, i);
      const double gA = pixel_or_zero(upstream.alpha, j, i);
      const double gD = pixel_or_zero(upstream.depth, j, i);
      if (gI == 0.0 && gA == 0.0 && gD == 0.0) continue;
      const double T_final = forward.transmittance(j, i);
      double T = T_final, S_I = T_final * options.background, S_D = 0.0;
      for (int k = forward.visited(j, i) - 1; k >= 0; --k) {
        const int n = forward.order[k];
        const Projected& pr = forward.projected[n];
        Sample s;
        if (!sample(pr, i, j, options.alpha_threshold, s)) continue;
        const double keep = 1.0 - s.alpha;
        const double T_k = T / keep;
        const double weight = s.alpha * T_k;
        ProjectedGradient& pg = out[n];
        pg.intensity += gI * weight;
        pg.depth += gD * weight;
        const double dL_dalpha =
            gI * (pr.intensity * T_k - S_I / keep) + gD * (pr.depth * T_k - S_D / keep) + gA * T_final / keep;
        S_I += pr.intensity * weight;
        S_D += pr.depth * weight;
        T = T_k;
        if (!(s.raw_alpha < kMaxAlpha)) continue;  // alpha = 0.99 is constant: no gradient
        pg.opacity += dL_dalpha * s.falloff;
        const double dL_dpower = dL_dalpha * s.raw_alpha;  // d exp(power) = exp(power) d power
        // power = -0.5 (a dx^2 + c dy^2) - b dx dy, d = pixel - mean2D.
        pg.mean2d += dL_dpower * Eigen::Vector2d(pr.conic[0] * s.dx + pr.conic[1] * s.dy,
                                                 pr.conic[1] * s.dx + pr.conic[2] * s.dy);
        pg.conic += dL_dpower * Eigen::Vector3d(-0.5 * s.dx * s.dx, -s.dx * s.dy, -0.5 * s.dy * s.dy);
      }
    }
  }

  return out;
}

RenderGradients render_backward(const std::vector<Gaussian>& gaussians, const Camera& camera,
                                const Eigen::Isometry3d& T_cw, const RenderOptions& options,
                                const RenderResult& forward, const PixelGradients& upstream) {
  const int N = static_cast<int>(gaussians.size());
  RenderGradients out;
  out.gaussians.assign(N, GaussianGradient{});
  for (GaussianGradient& g : out.gaussians) g.rotation.setZero();
  out.projected = rasterize_backward(camera, options, forward, upstream);

  // Gaussians: back through the projection. GW, Gt collect dL/dR_cw and dL/dt_cw for the pose.
  Eigen::Matrix3d GW = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Gt = Eigen::Vector3d::Zero();
  for (int n = 0; n < N; ++n) {
    if (forward.projected[n].culled) continue;
    const ProjectionDetail d = project_detail(gaussians[n], camera, T_cw);
    const Projected& pr = d.out;
    ProjectedGradient& pg = out.projected[n];
    GaussianGradient& gg = out.gaussians[n];
    gg.opacity_logit = pg.opacity * pr.opacity * (1.0 - pr.opacity);
    gg.f_dc = 0.5 + kShC0 * gaussians[n].f_dc > 0.0 ? pg.intensity * kShC0 : 0.0;

    const double x = pr.camera_point.x(), y = pr.camera_point.y(), z = pr.camera_point.z();
    const double fx = camera.fx, fy = camera.fy;
    Eigen::Vector3d gp(0.0, 0.0, pg.depth);
    gp += Eigen::Vector3d(pg.mean2d.x() * fx / z, pg.mean2d.y() * fy / z,
                          -(pg.mean2d.x() * fx * x + pg.mean2d.y() * fy * y) / (z * z));

    // conic = Sigma2D^-1: dL/dSigma2D = -C G C, G the symmetric matrix gradient of (a, b, c).
    Eigen::Matrix2d C, G;
    C << pr.conic[0], pr.conic[1], pr.conic[1], pr.conic[2];
    G << pg.conic[0], 0.5 * pg.conic[1], 0.5 * pg.conic[1], pg.conic[2];
    const Eigen::Matrix2d G2 = -C * G * C;
    // Sigma2D = J Sigma_c J^T + 0.3 I.
    const Eigen::Matrix3d Gsc = d.J.transpose() * G2 * d.J;
    const Eigen::Matrix<double, 2, 3> GJ = 2.0 * G2 * d.J * d.sigma_c;
    // J(tx, ty, z).
    const double z2 = z * z, z3 = z2 * z;
    const double dL_dtx = GJ(0, 2) * (-fx / z2), dL_dty = GJ(1, 2) * (-fy / z2);
    double gz = GJ(0, 0) * (-fx / z2) + GJ(1, 1) * (-fy / z2) + GJ(0, 2) * (2.0 * fx * d.tx / z3) +
                GJ(1, 2) * (2.0 * fy * d.ty / z3);
    // Clamped: tx = +-lim z, so dtx/dx = 0 and dtx/dz = tx / z.
    if (d.clamped_x) {
      gz += dL_dtx * d.tx / z;
    } else {
      gp.x() += dL_dtx;
    }
    if (d.clamped_y) {
      gz += dL_dty * d.ty / z;
    } else {
      gp.y() += dL_dty;
    }
    gp.z() += gz;

    // Sigma_c = W Sigma W^T, Sigma = M M^T, M = R S.
    const Eigen::Matrix3d Gsigma = d.W.transpose() * Gsc * d.W;
    GW += 2.0 * Gsc * d.W * d.sigma;
    const Eigen::Matrix3d GM = 2.0 * Gsigma * d.M;
    const Eigen::Matrix3d GR = GM * d.scale.asDiagonal();
    const Eigen::Matrix3d RtGM = d.R.transpose() * GM;
    for (int a = 0; a < 3; ++a) gg.log_scale[a] = RtGM(a, a) * d.scale[a];
    gg.rotation = quaternion_gradient(d, GR);

    // p_c = W mu + t.
    gg.mean = d.W.transpose() * gp;
    GW += gp * gaussians[n].mean.transpose();
    Gt += gp;
    pg.camera_point = gp;
    pg.camera_covariance = Gsc;
  }

  // Left perturbation: dW = hat(theta) W, dt = rho + theta x t. With B = W GW^T,
  // <GW, hat(theta) W> = tr(hat(theta) B) = -theta . vee(B - B^T).
  const Eigen::Matrix3d B = T_cw.linear() * GW.transpose();
  out.pose.head<3>() = Gt;
  out.pose.tail<3>() = -host::vee(B - B.transpose()) + T_cw.translation().cross(Gt);
  return out;
}

}  // namespace e2egs::reference
