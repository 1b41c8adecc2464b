// The optimiser's knot trajectory: interpolation, extrapolation, and the knot pull-back of pose
// gradients against the test oracle (tests/reference/pose_reference) and central differences.

#include "host/geometry/knot_trajectory.hpp"
#include "tests/reference/pose_reference.hpp"
#include "tests/reference/reference_fixtures.hpp"

#include <gtest/gtest.h>

namespace e2egs::testing {
namespace {

TEST(KnotTrajectory, InterpolatesBetweenKnotsAndExtrapolatesOutside) {
  std::mt19937 rng(3);
  host::KnotTrajectory trajectory;
  const Eigen::Isometry3d A = random_pose(rng), B = random_pose(rng, 0.3, 0.2) * A, C = random_pose(rng, 0.3, 0.2) * B;
  trajectory.add_knot(1.0, A);
  trajectory.add_knot(1.5, B);
  trajectory.add_knot(2.5, C);
  EXPECT_TRUE(trajectory.pose_at(1.5).isApprox(B, 1e-12));
  EXPECT_TRUE(trajectory.pose_at(2.5).isApprox(C, 1e-12));
  EXPECT_TRUE(trajectory.pose_at(2.0).isApprox(reference::interpolate_pose(B, C, 0.5), 1e-12));
  // As camera-to-world, the same curve is host::interpolate on the inverses.
  EXPECT_TRUE(trajectory.pose_at(1.2).inverse().isApprox(host::interpolate(A.inverse(), B.inverse(), 0.4), 1e-12));
  const auto before = trajectory.locate(0.5), after = trajectory.locate(3.0);
  EXPECT_EQ(before.knot0, 0u);
  EXPECT_DOUBLE_EQ(before.tau, -1.0);
  EXPECT_EQ(after.knot0, 1u);
  EXPECT_DOUBLE_EQ(after.tau, 1.5);
  EXPECT_THROW(trajectory.add_knot(2.5, C), std::invalid_argument);
  EXPECT_EQ(trajectory.camera_to_world().size(), 3u);
  EXPECT_THROW(host::KnotTrajectory().pose_at(0.0), std::out_of_range);
}

TEST(KnotTrajectory, GradientPullBackMatchesTheOracleAndFiniteDifferences) {
  std::mt19937 rng(8);
  const Eigen::Isometry3d T0 = random_pose(rng), T1 = random_pose(rng, 0.5, 0.4) * T0;
  host::KnotTrajectory trajectory;
  trajectory.add_knot(0.0, T0);
  trajectory.add_knot(0.05, T1);
  std::normal_distribution<double> n;
  host::Vector6d g;
  for (int k = 0; k < 6; ++k) g[k] = n(rng);
  for (double t : {0.0, 0.013, 0.05, 0.07}) {
    std::vector<host::Vector6d> grads;
    trajectory.accumulate_gradient(t, g, grads);
    const auto want = reference::knot_gradients(T0, T1, t / 0.05, g);
    EXPECT_LE((grads[0] - want.knot0).norm(), 1e-10 * (1 + want.knot0.norm())) << t;
    EXPECT_LE((grads[1] - want.knot1).norm(), 1e-10 * (1 + want.knot1.norm())) << t;
    // Central differences of f = g . Log(T(t) T(t)_unperturbed^-1) in each knot's perturbation.
    const Eigen::Isometry3d base = trajectory.pose_at(t);
    for (int knot = 0; knot < 2; ++knot)
      for (int k = 0; k < 6; ++k) {
        const double h = 1e-6;
        auto f = [&](double s) {
          host::KnotTrajectory moved;
          host::Vector6d d = host::Vector6d::Zero();
          d[k] = s;
          moved.add_knot(0.0, knot == 0 ? host::perturb(d, T0) : T0);
          moved.add_knot(0.05, knot == 1 ? host::perturb(d, T1) : T1);
          return g.dot(host::se3_log(moved.pose_at(t) * base.inverse()));
        };
        EXPECT_NEAR(grads[knot][k], (f(h) - f(-h)) / (2 * h), 1e-6) << "t " << t << " knot " << knot << " " << k;
      }
  }
}

}  // namespace
}  // namespace e2egs::testing
