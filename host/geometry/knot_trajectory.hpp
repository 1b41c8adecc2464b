#pragma once
// The trajectory the optimiser works on: world-to-camera knots T_cw,k at increasing times (chunk
// boundaries), the pose between knots k and k+1 at fraction tau
//   T_cw(tau) = Exp(tau eta) T_cw,k,  eta = Log(T_cw,k+1 T_cw,k^-1)
// (the SE(3) geodesic; as camera-to-world it is host::interpolate on the inverses), and outside
// the knots the first or last segment extrapolated at its constant twist.
//
// Gradients are for LEFT perturbations T <- Exp(delta) T (se3.hpp). A gradient g for the pose at
// fraction tau reaches the knots as A0^T g and A1^T g with
//   A0 = Ad_Exp(tau eta) - tau J_l(tau eta) J_r(eta)^-1,   A1 = tau J_l(tau eta) J_l(eta)^-1
// (first-order expansion of Log(Exp(d1) Exp(eta) Exp(-d0)) = eta + J_l^-1 d1 - J_r^-1 d0 and of
// Exp(tau (eta + e)) = Exp(tau J_l(tau eta) e) Exp(tau eta)).

#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace e2egs::host {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// d(pose at tau) = knot0 d0 + knot1 d1 for left perturbations d0, d1 of the two knots.
struct SegmentJacobians {
  Matrix6d knot0, knot1;
};
SegmentJacobians segment_jacobians(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau);
Eigen::Isometry3d segment_pose(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau);

class KnotTrajectory {
 public:
  struct Segment {
    size_t knot0 = 0, knot1 = 0;  // equal when the trajectory has one knot
    double tau = 0.0;             // fraction; < 0 or > 1 outside the knots
  };

  // Times must increase strictly (std::invalid_argument otherwise).
  void add_knot(double t, const Eigen::Isometry3d& T_cw);
  size_t size() const noexcept { return times_.size(); }
  bool empty() const noexcept { return times_.empty(); }
  double time(size_t k) const { return times_.at(k); }
  const Eigen::Isometry3d& knot(size_t k) const { return knots_.at(k); }
  void set_knot(size_t k, const Eigen::Isometry3d& T_cw) { knots_.at(k) = T_cw; }

  // The segment used for time t (std::out_of_range when empty).
  Segment locate(double t) const;
  Eigen::Isometry3d pose_at(double t) const;
  // Adds the pull-back of a left-perturbation gradient of pose_at(t) to knot_gradients (one
  // 6-vector per knot; resized to size() when smaller).
  void accumulate_gradient(double t, const Vector6d& gradient, std::vector<Vector6d>& knot_gradients) const;

  // Camera-to-world poses at the knot times (what trajectory.txt holds).
  Trajectory camera_to_world() const;

 private:
  std::vector<double> times_;
  std::vector<Eigen::Isometry3d> knots_;
};

}  // namespace e2egs::host
