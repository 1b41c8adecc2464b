#include "host/pipeline/motion_priors.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace e2egs::host::pipeline {

Matrix6d motion_prior_precision(double weight, double sigma_translation, double sigma_rotation_deg,
                                double flow_stiffness, double depth) {
  const bool finite = std::isfinite(weight) && std::isfinite(sigma_translation) && std::isfinite(sigma_rotation_deg) &&
                      std::isfinite(flow_stiffness) && std::isfinite(depth);
  if (!(finite && weight >= 0 && sigma_translation > 0 && sigma_rotation_deg > 0 && flow_stiffness >= 0 && depth > 0))
    throw std::invalid_argument(fmt::format("motion prior: weight {}, sigmas {} and {} degrees, flow stiffness {}, depth {}",
                                            weight, sigma_translation, sigma_rotation_deg, flow_stiffness, depth));
  const double sr = sigma_rotation_deg * M_PI / 180.0;
  Vector6d diagonal;
  diagonal << Eigen::Vector3d::Constant(weight / (sigma_translation * sigma_translation)),
      Eigen::Vector3d::Constant(weight / (sr * sr));
  // Exactly the diagonal at stiffness 1: S I S would round each entry differently (sqrt, square).
  if (flow_stiffness == 1.0) return diagonal.asDiagonal();
  // xi = S^-1 z, so the flow rho_x / d + theta_y is (sigma_t / d) z_0 + sigma_r z_4 over sqrt(weight).
  Vector6d ux = Vector6d::Zero(), uy = Vector6d::Zero();
  ux[0] = sigma_translation / depth, ux[4] = sr;
  uy[1] = sigma_translation / depth, uy[3] = -sr;
  ux.normalize(), uy.normalize();
  const Matrix6d whitened = Matrix6d::Identity() - (1.0 - flow_stiffness) * (ux * ux.transpose() + uy * uy.transpose());
  const Vector6d S = diagonal.cwiseSqrt();
  return S.asDiagonal() * whitened * S.asDiagonal();
}

std::vector<TrainingStepSettings::PosePrior> smoothness_priors(const KnotTrajectory& trajectory, size_t first_knot,
                                                               size_t last_knot, const Matrix6d& precision,
                                                               double cross_stiffness) {
  if (!(std::isfinite(cross_stiffness) && cross_stiffness >= 0))
    throw std::invalid_argument(fmt::format("smoothness prior: cross stiffness {}", cross_stiffness));
  std::vector<TrainingStepSettings::PosePrior> priors;
  for (size_t k = std::max<size_t>(1, first_knot); k <= last_knot && k + 1 < trajectory.size(); ++k) {
    const double tau =
        (trajectory.time(k) - trajectory.time(k - 1)) / (trajectory.time(k + 1) - trajectory.time(k - 1));
    Matrix6d knot_precision = precision;
    const Eigen::Vector3d step =
        (trajectory.knot(k + 1) * trajectory.knot(k - 1).inverse(Eigen::Isometry)).translation();
    if (cross_stiffness != 1.0 && step.norm() > 1e-12) {
      const Eigen::Vector3d d = step.normalized();
      const Eigen::Matrix3d along = d * d.transpose();
      Matrix6d A = Matrix6d::Identity();
      A.topLeftCorner<3, 3>() = along + std::sqrt(cross_stiffness) * (Eigen::Matrix3d::Identity() - along);
      knot_precision = A * precision * A;
    }
    priors.push_back({k, segment_pose(trajectory.knot(k - 1), trajectory.knot(k + 1), tau), knot_precision});
  }
  return priors;
}

}  // namespace e2egs::host::pipeline
