#include "host/geometry/knot_trajectory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace e2egs::host {

namespace {
Vector6d relative_twist(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1) {
  return se3_log(T_cw1 * T_cw0.inverse(Eigen::Isometry));
}
}  // namespace

Eigen::Isometry3d segment_pose(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau) {
  return se3_exp(tau * relative_twist(T_cw0, T_cw1)) * T_cw0;
}

SegmentJacobians segment_jacobians(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau) {
  const Vector6d eta = relative_twist(T_cw0, T_cw1);
  const Matrix6d tau_jl = tau * se3_left_jacobian(tau * eta);
  return {se3_adjoint(se3_exp(tau * eta)) - tau_jl * se3_right_jacobian_inverse(eta),
          tau_jl * se3_left_jacobian_inverse(eta)};
}

void KnotTrajectory::add_knot(double t, const Eigen::Isometry3d& T_cw) {
  if (!std::isfinite(t) || (!times_.empty() && !(t > times_.back())))
    throw std::invalid_argument(fmt::format("knot time {} must be finite and after the last knot", t));
  times_.push_back(t);
  knots_.push_back(T_cw);
}

KnotTrajectory::Segment KnotTrajectory::locate(double t) const {
  if (times_.empty()) throw std::out_of_range("pose of an empty trajectory");
  if (times_.size() == 1) return {0, 0, 0.0};
  // The segment whose start is the last knot at or before t, clamped to the first and last.
  const auto after = std::upper_bound(times_.begin(), times_.end(), t);
  size_t k0 = after == times_.begin() ? 0 : static_cast<size_t>(after - times_.begin()) - 1;
  k0 = std::min(k0, times_.size() - 2);
  return {k0, k0 + 1, (t - times_[k0]) / (times_[k0 + 1] - times_[k0])};
}

Eigen::Isometry3d KnotTrajectory::pose_at(double t) const {
  const Segment s = locate(t);
  if (s.knot0 == s.knot1) return knots_[s.knot0];
  return segment_pose(knots_[s.knot0], knots_[s.knot1], s.tau);
}

void KnotTrajectory::accumulate_gradient(double t, const Vector6d& gradient,
                                         std::vector<Vector6d>& knot_gradients) const {
  if (knot_gradients.size() < size()) knot_gradients.resize(size(), Vector6d::Zero());
  const Segment s = locate(t);
  if (s.knot0 == s.knot1) {
    knot_gradients[s.knot0] += gradient;
    return;
  }
  const SegmentJacobians j = segment_jacobians(knots_[s.knot0], knots_[s.knot1], s.tau);
  knot_gradients[s.knot0] += j.knot0.transpose() * gradient;
  knot_gradients[s.knot1] += j.knot1.transpose() * gradient;
}

Trajectory KnotTrajectory::camera_to_world() const {
  Trajectory out;
  for (size_t k = 0; k < size(); ++k) out.push_back({times_[k], knots_[k].inverse(Eigen::Isometry)});
  return out;
}

}  // namespace e2egs::host
