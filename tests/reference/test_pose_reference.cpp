// Two-knot pose interpolation and its knot Jacobians, against the geodesic's definition and
// central finite differences of left perturbations of each knot.
#include "tests/reference/pose_reference.hpp"
#include "tests/reference/reference_fixtures.hpp"

namespace e2egs::testing {
namespace {

using reference::Matrix6d;

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

TEST(PoseReference, InterpolationHitsTheKnotsAndIsTheCameraToWorldGeodesic) {
  std::mt19937 rng(51);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Isometry3d T0 = random_pose(rng, 1.0, 2.0), T1 = random_pose(rng, 1.0, 2.0);
    EXPECT_LT(max_abs((reference::interpolate_pose(T0, T1, 0.0)).matrix() - T0.matrix()), 1e-14);
    EXPECT_LT(max_abs((reference::interpolate_pose(T0, T1, 1.0)).matrix() - T1.matrix()), 1e-12);
    for (double tau : {0.25, 0.6}) {
      const Eigen::Isometry3d T_wc =
          host::interpolate(T0.inverse(Eigen::Isometry), T1.inverse(Eigen::Isometry), tau);
      EXPECT_LT(max_abs(reference::interpolate_pose(T0, T1, tau).inverse(Eigen::Isometry).matrix() - T_wc.matrix()),
                1e-12);
    }
  }
}

// Column i of each Jacobian: Log(T(tau; Exp(+-h e_i) knot) T(tau)^-1) / 2h. Step 1e-6; entries
// are O(1), so 1e-8 absolute covers truncation (~1e-12) and rounding (~1e-10).
TEST(PoseReference, KnotJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(52);
  const double h = 1e-6;
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Isometry3d T0 = random_pose(rng, 1.0, 1.5);
    // Relative motions from small to large (0.05 to 1.3 rad): both sides of the series switch.
    const Eigen::Isometry3d T1 = random_pose(rng, 0.05 + 0.25 * trial, 0.5) * T0;
    for (double tau : {0.0, 0.3, 0.75, 1.0}) {
      const reference::InterpolationJacobians J = reference::interpolation_jacobians(T0, T1, tau);
      const Eigen::Isometry3d T = reference::interpolate_pose(T0, T1, tau);
      const Eigen::Isometry3d T_inv = T.inverse(Eigen::Isometry);
      for (int i = 0; i < 6; ++i) {
        const host::Vector6d d = h * host::Vector6d::Unit(i);
        const host::Vector6d col0 =
            (host::se3_log(reference::interpolate_pose(host::perturb(d, T0), T1, tau) * T_inv) -
             host::se3_log(reference::interpolate_pose(host::perturb(-d, T0), T1, tau) * T_inv)) / (2 * h);
        const host::Vector6d col1 =
            (host::se3_log(reference::interpolate_pose(T0, host::perturb(d, T1), tau) * T_inv) -
             host::se3_log(reference::interpolate_pose(T0, host::perturb(-d, T1), tau) * T_inv)) / (2 * h);
        EXPECT_LT(max_abs(col0 - J.knot0.col(i)), 1e-8) << "trial " << trial << " tau " << tau << " column " << i;
        EXPECT_LT(max_abs(col1 - J.knot1.col(i)), 1e-8) << "trial " << trial << " tau " << tau << " column " << i;
      }
    }
  }
}

// The ends: tau = 0 moves with knot 0 alone, tau = 1 with knot 1 alone; the Jacobians add to
// the adjoint-transported identity when both knots move together (a rigid change of frame).
TEST(PoseReference, KnotJacobiansAtTheEndsAndUnderACommonMotion) {
  std::mt19937 rng(53);
  const Eigen::Isometry3d T0 = random_pose(rng, 1.0, 1.5), T1 = random_pose(rng, 0.7, 0.5) * T0;
  const auto at0 = reference::interpolation_jacobians(T0, T1, 0.0);
  EXPECT_LT(max_abs(at0.knot0 - Matrix6d::Identity()), 1e-14);
  EXPECT_LT(max_abs(at0.knot1), 1e-14);
  const auto at1 = reference::interpolation_jacobians(T0, T1, 1.0);
  EXPECT_LT(max_abs(at1.knot0), 1e-12);
  EXPECT_LT(max_abs(at1.knot1 - Matrix6d::Identity()), 1e-12);
  // Exp(d) applied to both knots applies Exp(d) to every interpolated pose: knot0 + knot1 = I.
  for (double tau : {0.2, 0.5, 0.9}) {
    const auto J = reference::interpolation_jacobians(T0, T1, tau);
    EXPECT_LT(max_abs(J.knot0 + J.knot1 - Matrix6d::Identity()), 1e-12) << tau;
  }
}

TEST(PoseReference, KnotGradientsAreTheTransposedJacobians) {
  std::mt19937 rng(54);
  const Eigen::Isometry3d T0 = random_pose(rng), T1 = random_pose(rng, 0.5, 0.3) * T0;
  host::Vector6d g;
  g << 0.3, -1.2, 0.5, 2.0, -0.7, 0.1;
  const auto J = reference::interpolation_jacobians(T0, T1, 0.4);
  const auto k = reference::knot_gradients(T0, T1, 0.4, g);
  EXPECT_LT(max_abs(k.knot0 - J.knot0.transpose() * g), 1e-15);
  EXPECT_LT(max_abs(k.knot1 - J.knot1.transpose() * g), 1e-15);
}

}  // namespace
}  // namespace e2egs::testing
