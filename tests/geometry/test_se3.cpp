#include "host/geometry/se3.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace e2egs::testing {
namespace {

using host::Vector6d;
constexpr double kPi = std::numbers::pi;

Eigen::Vector3d random_axis(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Angles that exercise every branch: zero, the series region, its boundary, large, and near pi.
std::vector<double> test_angles() {
  return {0.0,  1e-15, 1e-12, 1e-9, 1e-6,        1e-4,        1e-2 * (1 - 1e-9), 1e-2 * (1 + 1e-9),
          0.3,  1.0,   2.0,   3.0,  kPi - 1e-3,  kPi - 1e-6,  kPi - 1e-9};
}

Vector6d twist(const Eigen::Vector3d& rho, const Eigen::Vector3d& theta) {
  Vector6d xi;
  xi << rho, theta;
  return xi;
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

TEST(Se3, HatAndVeeAreInverseAndMatchTheCrossProduct) {
  const Eigen::Vector3d w(0.3, -1.2, 2.5), v(-0.7, 0.1, 0.4);
  EXPECT_LT(max_abs(host::hat(w) * v - w.cross(v)), 1e-15);
  EXPECT_LT(max_abs(host::vee(host::hat(w)) - w), 1e-15);
  EXPECT_LT(max_abs(host::hat(w) + host::hat(w).transpose()), 1e-15);
  const Vector6d xi = twist(v, w);
  EXPECT_LT(max_abs(host::se3_vee(host::se3_hat(xi)) - xi), 1e-15);
  EXPECT_EQ(host::se3_hat(xi).row(3), Eigen::RowVector4d::Zero());
}

// The closed forms against Eigen's general matrix exponential of the 4x4 twist.
TEST(Se3, ExpMatchesTheMatrixExponential) {
  std::mt19937 rng(1);
  for (double angle : test_angles()) {
    const Vector6d xi = twist(Eigen::Vector3d(0.4, -1.1, 0.7), angle * random_axis(rng));
    const Eigen::Matrix4d expected = host::se3_hat(xi).exp();
    EXPECT_LT(max_abs(host::se3_exp(xi).matrix() - expected), 1e-12) << "angle " << angle;
    const Eigen::Matrix3d R = host::so3_exp(xi.tail<3>());
    EXPECT_LT(max_abs(R.transpose() * R - Eigen::Matrix3d::Identity()), 1e-14) << "angle " << angle;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(Se3, LogInvertsExpFromTinyToNearPi) {
  std::mt19937 rng(2);
  for (double angle : test_angles()) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vector6d xi = twist(Eigen::Vector3d(0.5, -0.3, 2.0) * (trial + 1) * 0.1, angle * random_axis(rng));
      const Vector6d back = host::se3_log(host::se3_exp(xi));
      // Relative to the twist's size, plus rounding of the unit-scale matrix entries.
      EXPECT_LT(max_abs(back - xi), 1e-12 * (1.0 + xi.norm())) << "angle " << angle << " trial " << trial;
      EXPECT_LT(max_abs(host::so3_log(host::so3_exp(xi.tail<3>())) - xi.tail<3>()), 1e-13) << "angle " << angle;
    }
  }
}

TEST(Se3, ExpInvertsLogForRandomPoses) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5.0, 5.0), a(0.0, kPi);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Isometry3d T =
        host::make_pose(host::so3_exp(a(rng) * random_axis(rng)), Eigen::Vector3d(u(rng), u(rng), u(rng)));
    EXPECT_LT(max_abs(host::se3_exp(host::se3_log(T)).matrix() - T.matrix()), 1e-12);
    EXPECT_LE(host::so3_log(T.linear()).norm(), kPi + 1e-15);
  }
}

TEST(Se3, AtExactlyPiLogGivesAnAngleOfPiThatExpTakesBack) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d axis = random_axis(rng);
    const Eigen::Matrix3d R = host::so3_exp(kPi * axis);
    const Eigen::Vector3d w = host::so3_log(R);
    EXPECT_NEAR(w.norm(), kPi, 1e-9);
    EXPECT_NEAR(std::abs(w.normalized().dot(axis)), 1.0, 1e-9);  // +axis or -axis: the same rotation
    EXPECT_LT(max_abs(host::so3_exp(w) - R), 1e-9);
    const Eigen::Isometry3d T = host::make_pose(R, Eigen::Vector3d(1.0, 2.0, -3.0));
    EXPECT_LT(max_abs(host::se3_exp(host::se3_log(T)).matrix() - T.matrix()), 1e-9);
  }
}

TEST(Se3, SeriesAndClosedFormsAgreeAtTheSwitch) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  // 2e-16 apart: the functions barely change, so any jump is the switch's error.
  const Vector6d below = twist(Eigen::Vector3d(1, -1, 2), 1e-2 * (1 - 1e-14) * axis);
  const Vector6d above = twist(Eigen::Vector3d(1, -1, 2), 1e-2 * (1 + 1e-14) * axis);
  EXPECT_LT(max_abs(host::se3_exp(below).matrix() - host::se3_exp(above).matrix()), 1e-14);
  EXPECT_LT(max_abs(host::so3_left_jacobian_inverse(below.tail<3>()) - host::so3_left_jacobian_inverse(above.tail<3>())),
            1e-14);
}

// J_l(theta) is the map with Exp(theta + d) = Exp(J_l d) Exp(theta) to first order.
TEST(Se3, LeftJacobianMatchesFiniteDifferencesAndItsInverse) {
  std::mt19937 rng(5);
  for (double angle : {1e-6, 0.005, 0.7, 2.5}) {
    const Eigen::Vector3d theta = angle * random_axis(rng);
    const Eigen::Matrix3d J = host::so3_left_jacobian(theta);
    EXPECT_LT(max_abs(J * host::so3_left_jacobian_inverse(theta) - Eigen::Matrix3d::Identity()), 1e-13);
    const double h = 1e-7;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(i);
      const Eigen::Vector3d column =
          host::so3_log(host::so3_exp(theta + d) * host::so3_exp(theta).transpose()) / h;
      EXPECT_LT(max_abs(column - J.col(i)), 1e-6) << "angle " << angle << " column " << i;
    }
  }
}

// Left perturbation: a pure-translation delta moves the camera by rho in world coordinates.
TEST(Se3, PerturbationIsOnTheLeftInTheWorldFrame) {
  const Eigen::Isometry3d T = host::make_pose(host::so3_exp(Eigen::Vector3d(0.3, 1.0, -0.2)), Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector3d rho(0.1, -0.2, 0.3);
  const Eigen::Isometry3d moved = host::perturb(twist(rho, Eigen::Vector3d::Zero()), T);
  EXPECT_LT(max_abs(moved.translation() - (T.translation() + rho)), 1e-15);
  EXPECT_LT(max_abs(moved.linear() - T.linear()), 1e-15);
  // A pure rotation delta rotates about the world origin: the camera centre moves with it.
  const Eigen::Vector3d w(0.0, 0.0, 0.5);
  const Eigen::Isometry3d turned = host::perturb(twist(Eigen::Vector3d::Zero(), w), T);
  EXPECT_LT(max_abs(turned.translation() - host::so3_exp(w) * T.translation()), 1e-14);
  EXPECT_LT(max_abs(turned.linear() - host::so3_exp(w) * T.linear()), 1e-14);
}

TEST(Se3, QuaternionConversionsRoundTrip) {
  std::mt19937 rng(6);
  for (double angle : test_angles()) {
    const Eigen::Matrix3d R = host::so3_exp(angle * random_axis(rng));
    const Eigen::Quaterniond q = host::quaternion_from_rotation(R);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-14);
    EXPECT_LT(max_abs(host::rotation_from_quaternion(q) - R), 1e-14);
    // Any positive scale and either sign give the same rotation.
    const Eigen::Quaterniond scaled(-2.5 * q.coeffs());
    EXPECT_LT(max_abs(host::rotation_from_quaternion(scaled) - R), 1e-14);
  }
  // x, y, z, w: a quarter turn about z.
  const Eigen::Matrix3d Rz = host::rotation_from_quaternion(Eigen::Quaterniond(std::sqrt(0.5), 0, 0, std::sqrt(0.5)));
  EXPECT_LT(max_abs(Rz * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()), 1e-14);
  // Components so large that the plain norm overflows still give their rotation: a half turn about x + y.
  const Eigen::Matrix3d huge = host::rotation_from_quaternion(Eigen::Quaterniond(0, 1e308, 1e308, 0));
  EXPECT_LT(max_abs(huge * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()), 1e-14);
  EXPECT_THROW(host::rotation_from_quaternion(Eigen::Quaterniond(0, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(host::rotation_from_quaternion(Eigen::Quaterniond(INFINITY, 0, 0, 1)), std::invalid_argument);
  EXPECT_THROW(host::rotation_from_quaternion(Eigen::Quaterniond(NAN, 0, 0, 1)), std::invalid_argument);
}

TEST(Se3, NearestRotationRepairsRoundedMatricesAndReflections) {
  const Eigen::Matrix3d R = host::so3_exp(Eigen::Vector3d(0.4, -0.9, 1.3));
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 3e-6;
  noisy(2, 2) -= 2e-6;
  const Eigen::Matrix3d fixed = host::nearest_rotation(noisy);
  EXPECT_LT(max_abs(fixed.transpose() * fixed - Eigen::Matrix3d::Identity()), 1e-14);
  EXPECT_NEAR(fixed.determinant(), 1.0, 1e-14);
  EXPECT_LT(max_abs(fixed - R), 5e-6);
  Eigen::Matrix3d reflection = R;
  reflection.col(1) *= -1.0;
  EXPECT_NEAR(host::nearest_rotation(reflection).determinant(), 1.0, 1e-14);
}

}  // namespace
}  // namespace e2egs::testing
