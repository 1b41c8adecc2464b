#include "host/geometry/se3.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <stdexcept>

namespace e2egs::host {
namespace {

// Below this angle the closed forms lose digits to cancellation (worst: (theta - sin) / theta^3,
// about 1e-11 relative at 1e-2); the series, carried to theta^6, are exact to rounding there.
constexpr double kSeriesAngle = 1e-2;

// Coefficients of the SO(3) series, as functions of theta^2 (t2) and theta.
double sin_over_theta(double t2, double theta) {  // A = sin(theta) / theta
  if (theta < kSeriesAngle) return 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0));
  return std::sin(theta) / theta;
}

double one_minus_cos_over_theta2(double t2, double theta) {  // B = (1 - cos(theta)) / theta^2
  if (theta < kSeriesAngle) return 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0));
  const double s = std::sin(0.5 * theta);  // 1 - cos = 2 sin^2(theta/2), no cancellation
  return 2.0 * s * s / t2;
}

double theta_minus_sin_over_theta3(double t2, double theta) {  // C = (theta - sin(theta)) / theta^3
  if (theta < kSeriesAngle) return 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0));
  return (theta - std::sin(theta)) / (t2 * theta);
}

// D in V^-1 = I - K/2 + D K^2: D = (1 - (theta/2) cot(theta/2)) / theta^2. Written with the half
// angle, so it stays finite at theta = pi (where cot(pi/2) = 0) instead of dividing by sin(theta).
double left_jacobian_inverse_d(double t2, double theta) {
  if (theta < kSeriesAngle) return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
  const double half = 0.5 * theta;
  return (1.0 - half * std::cos(half) / std::sin(half)) / t2;
}

}  // namespace

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return W;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& W) { return {W(2, 1), W(0, 2), W(1, 0)}; }

Eigen::Matrix4d se3_hat(const Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.topLeftCorner<3, 3>() = hat(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  return X;
}

Vector6d se3_vee(const Eigen::Matrix4d& X) {
  Vector6d xi;
  xi << X.topRightCorner<3, 1>(), vee(X.topLeftCorner<3, 3>());
  return xi;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& theta) {
  const double t2 = theta.squaredNorm();
  const double angle = std::sqrt(t2);
  const Eigen::Matrix3d K = hat(theta);
  return Eigen::Matrix3d::Identity() + sin_over_theta(t2, angle) * K + one_minus_cos_over_theta2(t2, angle) * K * K;
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // the short way round: angle in [0, pi]
  const double n = q.vec().norm();
  const double w = q.w();
  // angle = 2 atan2(n, w); the rotation vector is (angle / n) * q.vec().
  double scale;
  if (n < 1e-8) {
    scale = 2.0 / w * (1.0 - n * n / (3.0 * w * w));  // series of 2 atan(n/w) / n; w ~ 1 here
  } else {
    scale = 2.0 * std::atan2(n, w) / n;
  }
  return scale * q.vec();
}

Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& theta) {
  const double t2 = theta.squaredNorm();
  const double angle = std::sqrt(t2);
  const Eigen::Matrix3d K = hat(theta);
  return Eigen::Matrix3d::Identity() + one_minus_cos_over_theta2(t2, angle) * K +
         theta_minus_sin_over_theta3(t2, angle) * K * K;
}

Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& theta) {
  const double t2 = theta.squaredNorm();
  const double angle = std::sqrt(t2);
  const Eigen::Matrix3d K = hat(theta);
  return Eigen::Matrix3d::Identity() - 0.5 * K + left_jacobian_inverse_d(t2, angle) * K * K;
}

Eigen::Isometry3d se3_exp(const Vector6d& xi) {
  const Eigen::Vector3d theta = xi.tail<3>();
  return make_pose(so3_exp(theta), so3_left_jacobian(theta) * xi.head<3>());
}

Vector6d se3_log(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d theta = so3_log(T.linear());
  Vector6d xi;
  xi << so3_left_jacobian_inverse(theta) * T.translation(), theta;
  return xi;
}

namespace {

// Series of sum_j (-1)^j w_j theta^(2j) / (2j + k)!, with weight w_j = j + 1 when `weighted`.
// Nine terms: below 0.5 rad the next term is under 1e-25 of the first.
double factorial_series(double t2, int k, bool weighted) {
  double factorial = 1.0;
  for (int i = 2; i <= k; ++i) factorial *= i;
  double sum = 0.0, power = 1.0;
  for (int j = 0; j < 9; ++j) {
    sum += (j % 2 == 0 ? 1.0 : -1.0) * (weighted ? j + 1.0 : 1.0) * power / factorial;
    power *= t2;
    factorial *= (2.0 * j + k + 1.0) * (2.0 * j + k + 2.0);
  }
  return sum;
}

// Barfoot's Q(rho, theta), the top-right block of the SE(3) left Jacobian:
//   Q = rho^/2 + c1 (th^ rho^ + rho^ th^ + th^ rho^ th^) + c2 (th^ th^ rho^ + rho^ th^ th^ - 3 th^ rho^ th^)
//       + c3 (th^ rho^ th^ th^ + th^ th^ rho^ th^),
// c1 = (theta - sin)/theta^3, c2 = (theta^2 + 2 cos - 2)/(2 theta^4), c3 = (2 theta - 3 sin + theta cos)/(2 theta^5).
// c3's closed form cancels to theta^5/60: at 0.5 rad it keeps ~13 digits, at 0.01 only ~6, so the
// series takes over below 0.5.
Eigen::Matrix3d se3_q_block(const Eigen::Vector3d& rho, const Eigen::Vector3d& theta) {
  const double t2 = theta.squaredNorm();
  const double angle = std::sqrt(t2);
  double c1, c2, c3;
  if (angle < 0.5) {
    c1 = factorial_series(t2, 3, false);
    c2 = factorial_series(t2, 4, false);
    c3 = factorial_series(t2, 5, true);
  } else {
    const double s = std::sin(angle), c = std::cos(angle);
    c1 = (angle - s) / (t2 * angle);
    c2 = (t2 + 2.0 * c - 2.0) / (2.0 * t2 * t2);
    c3 = (2.0 * angle - 3.0 * s + angle * c) / (2.0 * t2 * t2 * angle);
  }
  const Eigen::Matrix3d P = hat(rho), K = hat(theta);
  const Eigen::Matrix3d KP = K * P, PK = P * K, KPK = K * P * K, KK = K * K;
  return 0.5 * P + c1 * (KP + PK + KPK) + c2 * (KK * P + PK * K - 3.0 * KPK) + c3 * (KPK * K + K * KPK);
}

}  // namespace

Eigen::Matrix<double, 6, 6> se3_adjoint(const Eigen::Isometry3d& T) {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  A.topLeftCorner<3, 3>() = T.linear();
  A.topRightCorner<3, 3>() = hat(T.translation()) * T.linear();
  A.bottomRightCorner<3, 3>() = T.linear();
  return A;
}

Eigen::Matrix<double, 6, 6> se3_left_jacobian(const Vector6d& xi) {
  const Eigen::Matrix3d V = so3_left_jacobian(xi.tail<3>());
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  J.topLeftCorner<3, 3>() = V;
  J.topRightCorner<3, 3>() = se3_q_block(xi.head<3>(), xi.tail<3>());
  J.bottomRightCorner<3, 3>() = V;
  return J;
}

Eigen::Matrix<double, 6, 6> se3_left_jacobian_inverse(const Vector6d& xi) {
  // [V Q; 0 V]^-1 = [V^-1, -V^-1 Q V^-1; 0, V^-1].
  const Eigen::Matrix3d Vi = so3_left_jacobian_inverse(xi.tail<3>());
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  J.topLeftCorner<3, 3>() = Vi;
  J.topRightCorner<3, 3>() = -Vi * se3_q_block(xi.head<3>(), xi.tail<3>()) * Vi;
  J.bottomRightCorner<3, 3>() = Vi;
  return J;
}

Eigen::Matrix<double, 6, 6> se3_right_jacobian(const Vector6d& xi) { return se3_left_jacobian(-xi); }

Eigen::Matrix<double, 6, 6> se3_right_jacobian_inverse(const Vector6d& xi) { return se3_left_jacobian_inverse(-xi); }

Eigen::Isometry3d perturb(const Vector6d& delta, const Eigen::Isometry3d& T) { return se3_exp(delta) * T; }

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double tau) {
  if (tau == 0.0) return T0;  // exact endpoints, no round trip through Log/Exp
  if (tau == 1.0) return T1;
  return T0 * se3_exp(tau * se3_log(T0.inverse(Eigen::Isometry) * T1));
}

Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

Eigen::Matrix3d rotation_from_quaternion(const Eigen::Quaterniond& q) {
  // Divided by its largest component first, a finite quaternion's norm cannot overflow (1e308 1e308 0 1).
  if (!q.coeffs().allFinite()) throw std::invalid_argument("quaternion has zero or non-finite norm");
  const double largest = q.coeffs().cwiseAbs().maxCoeff();
  if (largest == 0.0) throw std::invalid_argument("quaternion has zero or non-finite norm");
  const Eigen::Vector4d scaled = q.coeffs() / largest;
  return Eigen::Quaterniond(scaled / scaled.norm()).toRotationMatrix();
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Isometry3d make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

}  // namespace e2egs::host
