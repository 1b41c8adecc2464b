// The SE(3) 6x6 adjoint and Jacobians, checked against their defining identities, finite
// differences and the power series J_l = sum_n ad^n / (n + 1)!.
#include "host/geometry/se3.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <vector>

namespace e2egs::testing {
namespace {

using host::Vector6d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

Eigen::Vector3d random_axis(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Both sides of the 0.5 rad series switch, tiny angles and angles near pi.
std::vector<double> jacobian_angles() {
  return {0.0, 1e-9, 1e-4, 1e-2, 0.3, 0.5 * (1 - 1e-12), 0.5 * (1 + 1e-12), 1.0, 2.0, 3.0, std::numbers::pi - 1e-3};
}

Vector6d twist(const Eigen::Vector3d& rho, const Eigen::Vector3d& theta) {
  Vector6d xi;
  xi << rho, theta;
  return xi;
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// ad_xi for the [rho; theta] ordering: [hat(theta), hat(rho); 0, hat(theta)].
Matrix6d small_adjoint(const Vector6d& xi) {
  Matrix6d a = Matrix6d::Zero();
  a.topLeftCorner<3, 3>() = host::hat(xi.tail<3>());
  a.topRightCorner<3, 3>() = host::hat(xi.head<3>());
  a.bottomRightCorner<3, 3>() = host::hat(xi.tail<3>());
  return a;
}

TEST(Se3Jacobians, AdjointConjugatesTheExponential) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d T =
        host::make_pose(host::so3_exp(2.0 * random_axis(rng)), Eigen::Vector3d(1.0, -2.0, 0.5) * (trial * 0.2));
    const Vector6d xi = twist(Eigen::Vector3d(0.3, 0.2, -0.4), 0.7 * random_axis(rng));
    const Eigen::Matrix4d lhs = (T * host::se3_exp(xi) * T.inverse(Eigen::Isometry)).matrix();
    EXPECT_LT(max_abs(lhs - host::se3_exp(host::se3_adjoint(T) * xi).matrix()), 1e-13);
  }
}

// The power series converges for every angle; 60 terms reach rounding below pi.
TEST(Se3Jacobians, LeftJacobianMatchesThePowerSeries) {
  std::mt19937 rng(12);
  for (double angle : jacobian_angles()) {
    const Vector6d xi = twist(Eigen::Vector3d(0.8, -0.5, 1.2), angle * random_axis(rng));
    const Matrix6d ad = small_adjoint(xi);
    Matrix6d series = Matrix6d::Zero(), term = Matrix6d::Identity();
    for (int n = 0; n < 60; ++n) {
      series += term;
      term = term * ad / (n + 2.0);
    }
    EXPECT_LT(max_abs(host::se3_left_jacobian(xi) - series), 1e-13) << "angle " << angle;
    EXPECT_LT(max_abs(host::se3_left_jacobian(xi) * host::se3_left_jacobian_inverse(xi) - Matrix6d::Identity()), 1e-13)
        << "angle " << angle;
  }
}

// Central differences of Exp(xi + d) against Exp(J_l d) Exp(xi) and Exp(xi) Exp(J_r d): step 1e-6,
// so truncation is ~1e-12 and rounding ~1e-10; 1e-8 leaves margin.
TEST(Se3Jacobians, LeftAndRightJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(13);
  const double h = 1e-6;
  for (double angle : jacobian_angles()) {
    if (angle > 3.0) continue;  // Log's branch near pi makes the differences ill-conditioned
    const Vector6d xi = twist(Eigen::Vector3d(-0.6, 0.9, 0.4), angle * random_axis(rng));
    const Eigen::Isometry3d X = host::se3_exp(xi);
    const Matrix6d Jl = host::se3_left_jacobian(xi), Jr = host::se3_right_jacobian(xi);
    for (int i = 0; i < 6; ++i) {
      const Vector6d d = h * Vector6d::Unit(i);
      const Eigen::Isometry3d plus = host::se3_exp(xi + d), minus = host::se3_exp(xi - d);
      const Vector6d left =
          (host::se3_log(plus * X.inverse(Eigen::Isometry)) - host::se3_log(minus * X.inverse(Eigen::Isometry))) / (2 * h);
      const Vector6d right =
          (host::se3_log(X.inverse(Eigen::Isometry) * plus) - host::se3_log(X.inverse(Eigen::Isometry) * minus)) / (2 * h);
      EXPECT_LT(max_abs(left - Jl.col(i)), 1e-8) << "angle " << angle << " column " << i;
      EXPECT_LT(max_abs(right - Jr.col(i)), 1e-8) << "angle " << angle << " column " << i;
    }
    EXPECT_LT(max_abs(host::se3_right_jacobian_inverse(xi) * Jr - Matrix6d::Identity()), 1e-13);
  }
}

// J_l = Ad_Exp(xi) J_r: the two Jacobians are one map seen from either side.
TEST(Se3Jacobians, LeftIsAdjointTimesRight) {
  std::mt19937 rng(14);
  for (double angle : jacobian_angles()) {
    const Vector6d xi = twist(Eigen::Vector3d(0.2, 0.4, -0.9), angle * random_axis(rng));
    const Matrix6d lhs = host::se3_left_jacobian(xi);
    EXPECT_LT(max_abs(lhs - host::se3_adjoint(host::se3_exp(xi)) * host::se3_right_jacobian(xi)), 1e-13)
        << "angle " << angle;
  }
}

TEST(Se3Jacobians, SeriesAndClosedFormAgreeAtTheSwitch) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -1.0, 0.6).normalized();
  const Vector6d below = twist(Eigen::Vector3d(1, 2, -1), 0.5 * (1 - 1e-14) * axis);
  const Vector6d above = twist(Eigen::Vector3d(1, 2, -1), 0.5 * (1 + 1e-14) * axis);
  EXPECT_LT(max_abs(host::se3_left_jacobian(below) - host::se3_left_jacobian(above)), 1e-14);
}

}  // namespace
}  // namespace e2egs::testing
