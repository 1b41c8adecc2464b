// Adam on SE(3) poses: converges on a pose-alignment objective, skips non-finite gradients, and
// sizes its steps by the translation scale and the epsilon.

#include "host/train/pose_adam.hpp"
#include "tests/reference/reference_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

TEST(PoseAdam, ConvergesFromFiveDegreesAndFiveCentimetres) {
  std::mt19937 rng(4);
  const Eigen::Isometry3d target = random_pose(rng);
  host::Vector6d offset;
  offset << 0.03, -0.03, 0.028, 0.05, 0.05, -0.05;  // ~5 cm, ~5 degrees
  Eigen::Isometry3d T = host::perturb(offset, target);
  host::PoseAdam adam({1e-3});
  for (int it = 0; it < 3000; ++it) {
    // f = 0.5 |Log(T target^-1)|^2; for the left perturbation its gradient is J_l^-T Log(.)
    const host::Vector6d error = host::se3_log(T * target.inverse());
    const double lr = 1e-3 * (it < 2000 ? 1.0 : 0.1);
    ASSERT_TRUE(adam.step(0, host::se3_left_jacobian_inverse(error).transpose() * error, T, lr));
  }
  const host::Vector6d error = host::se3_log(T * target.inverse());
  EXPECT_LT(error.tail<3>().norm(), 0.1 * M_PI / 180);
  EXPECT_LT(error.head<3>().norm(), 1e-3);
}

TEST(PoseAdam, SkipsNonFiniteGradients) {
  host::PoseAdam adam;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  host::Vector6d g = host::Vector6d::Ones();
  g[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(adam.step(3, g, T));
  EXPECT_TRUE(T.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(adam.step(3, host::Vector6d::Ones(), T));
  // Adam's first step moves every component by the learning rate.
  EXPECT_NEAR(host::se3_log(T).norm(), 1e-4 * std::sqrt(6.0), 1e-9);
}

TEST(PoseAdam, TranslationScaleSizesTheTranslationSteps) {
  // lr.pose_translation_depth: Adam's first step is lr per component, times the scale for the
  // translation; the rotation's is unchanged.
  for (double scale : {1.0, 3.5, 0.25}) {
    host::PoseAdam adam({1e-3});
    adam.set_translation_scale(scale);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    host::Vector6d g;
    g << 2.0, -5.0, 1e-3, -7.0, 0.5, 3.0;
    ASSERT_TRUE(adam.step(0, g, T));
    const host::Vector6d moved = host::se3_log(T);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(moved[i], -std::copysign(1e-3 * scale, g[i]), 1e-7 * scale) << i;
    for (int i = 3; i < 6; ++i) EXPECT_NEAR(moved[i], -std::copysign(1e-3, g[i]), 1e-7) << i;
  }
}

TEST(PoseAdam, EpsilonMakesSmallGradientsStepInProportion) {
  // lr.pose_epsilon: the first step is -lr g / (|g| + eps) per component. At eps 1 a component
  // whose gradient is 1e-3 moves a thousandth of lr, one at 100 about lr; at Adam's 1e-8 both move lr.
  // The override is per step: the same pose's state then steps with the settings' epsilon again.
  host::Vector6d g;
  g << 1e-3, -100.0, 0.5, -1e-3, 2.0, -0.25;
  for (double epsilon : {1.0, 1e-8, 0.1}) {
    host::PoseAdam adam({1e-3});
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    ASSERT_TRUE(adam.step(0, g, T, 1e-3, epsilon));
    const host::Vector6d moved = host::se3_log(T);
    for (int i = 0; i < 6; ++i) {
      const double expected = -1e-3 * g[i] / (std::abs(g[i]) + epsilon);
      EXPECT_NEAR(moved[i], expected, 1e-9 + 1e-6 * std::abs(expected)) << "epsilon " << epsilon << ", " << i;
    }
  }
  // A constant gradient keeps m_hat = g and v_hat = g^2, so the second step, at the settings'
  // epsilon, is -lr sign(g) on the moments the overridden first step left.
  host::PoseAdam adam({1e-3});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  ASSERT_TRUE(adam.step(0, g, T, 1e-3, 1.0));
  ASSERT_TRUE(adam.step(0, g, T));
  host::Vector6d first, second;
  for (int i = 0; i < 6; ++i) {
    first[i] = -1e-3 * g[i] / (std::abs(g[i]) + 1.0);
    second[i] = -1e-3 * g[i] / (std::abs(g[i]) + 1e-8);
  }
  const Eigen::Isometry3d expected = host::perturb(second, host::perturb(first, Eigen::Isometry3d::Identity()));
  EXPECT_LT(host::se3_log(T * expected.inverse()).norm(), 1e-12);
}

}  // namespace
}  // namespace e2egs::testing
