#include "host/pipeline/motion_priors.hpp"

#include <fmt/format.h>

#include "host/geometry/se3.hpp"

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

Matrix6d speed_held_precision(const Matrix6d& precision, const Eigen::Vector3d& step, double heading_stiffness,
                              double rotation_stiffness) {
  for (double s : {heading_stiffness, rotation_stiffness})
    if (!(std::isfinite(s) && s >= 0)) throw std::invalid_argument(fmt::format("motion prior: stiffness {}", s));
  if ((heading_stiffness == 1.0 && rotation_stiffness == 1.0) || !(step.norm() > 1e-12)) return precision;
  const Eigen::Vector3d d = step.normalized();
  const Eigen::Matrix3d along = d * d.transpose();
  Matrix6d A = Matrix6d::Zero();
  A.topLeftCorner<3, 3>() = along + std::sqrt(heading_stiffness) * (Eigen::Matrix3d::Identity() - along);
  A.bottomRightCorner<3, 3>() = std::sqrt(rotation_stiffness) * Eigen::Matrix3d::Identity();
  return A * precision * A;
}

Matrix6d roll_scaled_precision(const Matrix6d& precision, double roll_stiffness) {
  if (!(std::isfinite(roll_stiffness) && roll_stiffness >= 0))
    throw std::invalid_argument(fmt::format("motion prior: roll stiffness {}", roll_stiffness));
  if (roll_stiffness == 1.0) return precision;
  Vector6d b = Vector6d::Ones();
  b[5] = std::sqrt(roll_stiffness);
  return b.asDiagonal() * precision * b.asDiagonal();
}

Eigen::Isometry3d roll_decayed_step(const Eigen::Isometry3d& step, double decay) {
  if (!(decay >= 0.0 && decay <= 1.0)) throw std::invalid_argument(fmt::format("motion prior: roll decay {}", decay));
  if (decay == 0.0) return step;
  Eigen::Vector3d theta = so3_log(step.linear());
  theta.z() *= 1.0 - decay;
  Eigen::Isometry3d decayed = step;
  decayed.linear() = so3_exp(theta);
  return decayed;
}

Vector6d rotation_trend_step(const Vector6d& step, const Vector6d& earlier_step, double fraction, uint32_t chunks) {
  if (!(fraction >= 0.0 && std::isfinite(fraction)) || chunks == 0)
    throw std::invalid_argument(fmt::format("motion prior: rotation trend {} over {} chunks", fraction, chunks));
  Vector6d carried = step;
  if (fraction == 0.0) return carried;
  carried.tail<3>() += fraction * (step.tail<3>() - earlier_step.tail<3>()) / static_cast<double>(chunks);
  return carried;
}

namespace {

// The mean of knot k's prior at reach 2: the cubic (quadratic at a path end) through the knots up
// to two either side, in the tangent space at knot k - 1 (Lagrange weights in time), so that a
// trajectory whose twist is a cubic in time, a constant acceleration among them, is left where it is.
Eigen::Isometry3d polynomial_mean(const KnotTrajectory& trajectory, size_t k) {
  std::vector<size_t> neighbours;
  for (size_t j = k >= 2 ? k - 2 : 0; j <= k + 2 && j < trajectory.size(); ++j)
    if (j != k) neighbours.push_back(j);
  const Eigen::Isometry3d base = trajectory.knot(k - 1);
  const Eigen::Isometry3d base_inverse = base.inverse(Eigen::Isometry);
  Vector6d xi = Vector6d::Zero();
  for (size_t j : neighbours) {
    double weight = 1.0;
    for (size_t m : neighbours)
      if (m != j)
        weight *= (trajectory.time(k) - trajectory.time(m)) / (trajectory.time(j) - trajectory.time(m));
    if (j != k - 1) xi += weight * se3_log(trajectory.knot(j) * base_inverse);
  }
  return se3_exp(xi) * base;
}

}  // namespace

std::vector<TrainingStepSettings::PosePrior> smoothness_priors(const KnotTrajectory& trajectory, size_t first_knot,
                                                               size_t last_knot, const Matrix6d& precision,
                                                               double cross_stiffness, const SmoothingReach& reach) {
  if (!(std::isfinite(cross_stiffness) && cross_stiffness >= 0))
    throw std::invalid_argument(fmt::format("smoothness prior: cross stiffness {}", cross_stiffness));
  for (uint32_t r : {reach.heading, reach.speed, reach.rotation})
    if (r != 1 && r != 2) throw std::invalid_argument(fmt::format("smoothness prior: reach {}", r));
  if (reach.roll > 2) throw std::invalid_argument(fmt::format("smoothness prior: roll reach {}", reach.roll));
  const uint32_t roll_reach = reach.roll == 0 ? reach.rotation : reach.roll;
  std::vector<TrainingStepSettings::PosePrior> priors;
  for (size_t k = std::max<size_t>(1, first_knot); k <= last_knot && k + 1 < trajectory.size(); ++k) {
    const double tau =
        (trajectory.time(k) - trajectory.time(k - 1)) / (trajectory.time(k + 1) - trajectory.time(k - 1));
    const Eigen::Vector3d step =
        (trajectory.knot(k + 1) * trajectory.knot(k - 1).inverse(Eigen::Isometry)).translation();
    const Matrix6d knot_precision = speed_held_precision(precision, step, cross_stiffness, 1.0);
    const bool moving = step.norm() > 1e-12;
    const Eigen::Vector3d d = moving ? step.normalized() : Eigen::Vector3d::Zero();
    const Eigen::Matrix3d along = d * d.transpose();
    // Reach 2 needs a second knot on at least one side; else the geodesic is all there is.
    const bool wider = k >= 2 || k + 2 < trajectory.size();
    auto mean_at = [&](uint32_t r) {
      return r == 2 && wider ? polynomial_mean(trajectory, k)
                             : segment_pose(trajectory.knot(k - 1), trajectory.knot(k + 1), tau);
    };
    const bool uniform = reach.speed == reach.heading || !moving;
    if (uniform && reach.rotation == reach.heading && roll_reach == reach.heading) {
      priors.push_back({k, mean_at(reach.heading), knot_precision});
      continue;
    }
    // The parts a reach holds: the speed (translation along d), the heading (across d; all of the
    // translation when the neighbours do not move), the pitch and yaw, the roll.
    for (uint32_t r : {1u, 2u}) {
      Matrix6d part = Matrix6d::Zero();
      if (reach.speed == r && !uniform) part.topLeftCorner<3, 3>() += along;
      if (reach.heading == r)
        part.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity() - (uniform ? Eigen::Matrix3d::Zero() : along);
      if (reach.rotation == r) part(3, 3) = part(4, 4) = 1.0;
      if (roll_reach == r) part(5, 5) = 1.0;
      if (part.isZero(0.0)) continue;
      priors.push_back({k, mean_at(r), part * knot_precision * part});
    }
  }
  return priors;
}

}  // namespace e2egs::host::pipeline
