#pragma once
// Lie-group helpers for rotations SO(3) and rigid motions SE(3), in double precision.
//
// Tangent vectors of SE(3) are 6-vectors ordered [rho; theta]: rho (translation part) first,
// theta (rotation vector, axis * angle in radians) last. Exp and Log are exact inverses for
// rotation angles in [0, pi); at exactly pi the axis sign is ambiguous and Log picks one.
//
// Perturbation convention (used by every optimiser in the engine): LEFT, in the world frame,
//   T <- Exp(delta) * T,
// so for T = T_world_camera, delta is a motion expressed in world coordinates. See perturb().

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace e2egs::host {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// hat(w) * v == w.cross(v); vee inverts it (reads the skew part only, no symmetry check).
Eigen::Matrix3d hat(const Eigen::Vector3d& w);
Eigen::Vector3d vee(const Eigen::Matrix3d& W);

// 4x4 twist matrix [hat(theta) rho; 0 0] and back.
Eigen::Matrix4d se3_hat(const Vector6d& xi);
Vector6d se3_vee(const Eigen::Matrix4d& X);

// Rodrigues' formula; Taylor series below 1e-4 rad keep it accurate to rounding for tiny angles.
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& theta);
// Rotation vector of angle in [0, pi]. Goes through the quaternion (Eigen's branch-on-largest-
// diagonal extraction), so it stays accurate both near 0 and near pi, unlike acos((tr R - 1) / 2).
// `R` must be a rotation (orthonormal, det +1).
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

// Exp([rho; theta]) = [so3_exp(theta), V(theta) * rho; 0 1], V the SO(3) left Jacobian.
Eigen::Isometry3d se3_exp(const Vector6d& xi);
// Inverse of se3_exp; V^-1 is evaluated in a form that stays finite up to and at angle pi.
Vector6d se3_log(const Eigen::Isometry3d& T);

// SO(3) left Jacobian V(theta) and its inverse (the matrices se3_exp / se3_log apply to rho).
Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& theta);
Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& theta);

// SE(3) 6x6 matrices, for the [rho; theta] ordering above.
// Adjoint: T Exp(xi) T^-1 = Exp(Ad_T xi), Ad_T = [R, hat(t) R; 0, R].
Eigen::Matrix<double, 6, 6> se3_adjoint(const Eigen::Isometry3d& T);
// Left Jacobian: Exp(xi + d) = Exp(J_l(xi) d) Exp(xi) to first order; J_l = [V, Q; 0, V] with V the
// SO(3) left Jacobian and Q Barfoot's coupling block (series below 0.5 rad, where the closed
// form's fifth-order cancellation would cost digits). The inverse is the exact block inverse.
Eigen::Matrix<double, 6, 6> se3_left_jacobian(const Vector6d& xi);
Eigen::Matrix<double, 6, 6> se3_left_jacobian_inverse(const Vector6d& xi);
// Right Jacobian: Exp(xi + d) = Exp(xi) Exp(J_r(xi) d); J_r(xi) = J_l(-xi).
Eigen::Matrix<double, 6, 6> se3_right_jacobian(const Vector6d& xi);
Eigen::Matrix<double, 6, 6> se3_right_jacobian_inverse(const Vector6d& xi);

// The left-perturbation update T <- Exp(delta) * T.
Eigen::Isometry3d perturb(const Vector6d& delta, const Eigen::Isometry3d& T);

// Geodesic interpolation T0 * Exp(tau * Log(T0^-1 * T1)): tau = 0 gives T0, tau = 1 gives T1, and
// tau outside [0, 1] extrapolates at constant body velocity. Between poses whose relative
// rotation is below pi this is the constant-twist (screw) motion from T0 to T1.
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double tau);

// Unit quaternion of a rotation, sign chosen with w >= 0.
Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R);
// Rotation of a quaternion of any non-zero norm (normalised first); throws std::invalid_argument
// for a zero or non-finite quaternion. Readers check first and report the file and line.
Eigen::Matrix3d rotation_from_quaternion(const Eigen::Quaterniond& q);

// Nearest rotation to M in the Frobenius norm (SVD, det forced to +1): repairs matrices read from
// text files whose rows are orthonormal only to the printed digits.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M);

// The pose [R t; 0 1] (R is taken as given: pass a rotation).
Eigen::Isometry3d make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

}  // namespace e2egs::host
