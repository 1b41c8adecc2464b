#pragma once
// CPU reference of the two-knot pose interpolation inside a chunk and of its knot gradients.
//
// Knots are world-to-camera poses T_cw0, T_cw1; the pose at fraction tau in [0, 1] is
//   T_cw(tau) = Exp(tau eta) T_cw0,  eta = Log(T_cw1 T_cw0^-1)
// (the SE(3) geodesic; as camera-to-world it is T_wc0 Exp(tau Log(T_wc0^-1 T_wc1)), i.e.
// host::interpolate on the inverses). Gradients are for LEFT perturbations of each knot,
// T_cwk <- Exp(delta_k) T_cwk. To first order
//   Log(Exp(d1) Exp(eta) Exp(-d0)) = eta + J_l(eta)^-1 d1 - J_r(eta)^-1 d0,
//   Exp(tau (eta + e)) = Exp(tau J_l(tau eta) e) Exp(tau eta),
//   Exp(tau eta) Exp(d0) = Exp(Ad_Exp(tau eta) d0) Exp(tau eta),
// so the interpolated pose moves by
//   delta(tau) = [Ad_Exp(tau eta) - tau J_l(tau eta) J_r(eta)^-1] d0 + [tau J_l(tau eta) J_l(eta)^-1] d1,
// and a gradient g for delta(tau) gives g0 = A0^T g, g1 = A1^T g with A0, A1 the brackets
// (J_l, J_r the SE(3) 6x6 left/right Jacobians, J_r(x) = J_l(-x)).

#include "host/geometry/se3.hpp"

#include <Eigen/Geometry>

namespace e2egs::reference {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau);

// delta(tau) = knot0 * delta0 + knot1 * delta1.
struct InterpolationJacobians {
  Matrix6d knot0, knot1;
};
InterpolationJacobians interpolation_jacobians(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1,
                                               double tau);

struct KnotGradients {
  host::Vector6d knot0 = host::Vector6d::Zero(), knot1 = host::Vector6d::Zero();
};
// Pulls the gradient for the interpolated pose's left perturbation back to the two knots.
KnotGradients knot_gradients(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau,
                             const host::Vector6d& pose_gradient);

}  // namespace e2egs::reference
