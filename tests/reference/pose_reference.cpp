#include "tests/reference/pose_reference.hpp"

namespace e2egs::reference {
namespace {

host::Vector6d relative_twist(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1) {
  return host::se3_log(T_cw1 * T_cw0.inverse(Eigen::Isometry));
}

}  // namespace

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau) {
  return host::se3_exp(tau * relative_twist(T_cw0, T_cw1)) * T_cw0;
}

InterpolationJacobians interpolation_jacobians(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1,
                                               double tau) {
  const host::Vector6d eta = relative_twist(T_cw0, T_cw1);
  const Matrix6d tau_jl = tau * host::se3_left_jacobian(tau * eta);
  InterpolationJacobians j;
  j.knot0 = host::se3_adjoint(host::se3_exp(tau * eta)) - tau_jl * host::se3_right_jacobian_inverse(eta);
  j.knot1 = tau_jl * host::se3_left_jacobian_inverse(eta);
  return j;
}

KnotGradients knot_gradients(const Eigen::Isometry3d& T_cw0, const Eigen::Isometry3d& T_cw1, double tau,
                             const host::Vector6d& pose_gradient) {
  const InterpolationJacobians j = interpolation_jacobians(T_cw0, T_cw1, tau);
  KnotGradients g;
  g.knot0 = j.knot0.transpose() * pose_gradient;
  g.knot1 = j.knot1.transpose() * pose_gradient;
  return g;
}

}  // namespace e2egs::reference
