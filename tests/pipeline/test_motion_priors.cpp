// The knot priors of host/pipeline/motion_priors.hpp: the precision from sigmas, and the
// smoothness prior's means, which must vanish on a constant-velocity trajectory (also with uneven
// knot spacing), sit on the neighbours' geodesic when a knot is moved off it, and skip knots
// without two neighbours.

#include "host/pipeline/motion_priors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::KnotTrajectory;
using host::se3_exp;
using host::se3_log;
using host::Vector6d;
using host::pipeline::motion_prior_precision;
using host::pipeline::smoothness_priors;

Vector6d twist_per_second() {
  Vector6d xi;
  xi << 0.8, -0.1, 0.3, 0.05, -0.2, 0.1;
  return xi;
}

// Knots at the given times on T_cw(t) = Exp(t xi) T0.
KnotTrajectory constant_velocity(const std::vector<double>& times) {
  Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
  T0.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T0.translation() = Eigen::Vector3d(0.4, -0.2, 1.0);
  KnotTrajectory trajectory;
  for (double t : times) trajectory.add_knot(t, se3_exp(t * twist_per_second()) * T0);
  return trajectory;
}

double distance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return se3_log(a * b.inverse(Eigen::Isometry)).norm();
}

TEST(MotionPriors, PrecisionIsWeightOverSigmaSquared) {
  const Vector6d p = motion_prior_precision(0.5, 0.02, 0.25);
  const double sr = 0.25 * M_PI / 180.0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(p[i], 0.5 / (0.02 * 0.02));
    EXPECT_DOUBLE_EQ(p[3 + i], 0.5 / (sr * sr));
  }
  EXPECT_EQ(motion_prior_precision(0.0, 0.02, 0.25), Vector6d::Zero());
  EXPECT_THROW(motion_prior_precision(-1.0, 0.02, 0.25), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.0, 0.25), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, -0.1), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(NAN, 0.02, 0.25), std::invalid_argument);
}

TEST(MotionPriors, SmoothnessMeansVanishAtConstantVelocity) {
  // Uneven spacing: the mean must sit at the knot's time fraction, not half-way.
  const KnotTrajectory trajectory = constant_velocity({0.0, 0.05, 0.15, 0.2, 0.35});
  const Vector6d precision = Vector6d::Constant(3.0);
  const auto priors = smoothness_priors(trajectory, 0, trajectory.size() - 1, precision);
  ASSERT_EQ(priors.size(), 3u) << "knots 1, 2 and 3 have two neighbours";
  for (size_t i = 0; i < priors.size(); ++i) {
    EXPECT_EQ(priors[i].knot, i + 1);
    EXPECT_EQ(priors[i].precision, precision);
    EXPECT_LT(distance(priors[i].mean, trajectory.knot(priors[i].knot)), 1e-12) << "knot " << priors[i].knot;
  }
}

TEST(MotionPriors, SmoothnessMeanIsTheNeighboursGeodesic) {
  KnotTrajectory trajectory = constant_velocity({0.0, 0.1, 0.2, 0.3});
  const Eigen::Isometry3d on_path = trajectory.knot(2);
  Vector6d kick;
  kick << 0.01, 0.02, -0.01, 0.003, -0.002, 0.004;
  trajectory.set_knot(2, se3_exp(kick) * on_path);
  const auto priors = smoothness_priors(trajectory, 2, 2, Vector6d::Ones());
  ASSERT_EQ(priors.size(), 1u);
  EXPECT_EQ(priors[0].knot, 2u);
  // Knots 1 and 3 are unmoved, so the mean is where knot 2 was, and xi = Log(T mean^-1) the kick.
  EXPECT_LT(distance(priors[0].mean, on_path), 1e-12);
  EXPECT_LT((se3_log(trajectory.knot(2) * priors[0].mean.inverse(Eigen::Isometry)) - kick).norm(), 1e-12);
  // Knot 1's mean moves with knot 2 (its right neighbour); knot 3, the last, gets no prior.
  for (size_t k : {size_t{1}, size_t{3}}) {
    const auto p = smoothness_priors(trajectory, k, k, Vector6d::Ones());
    if (k == 3) {
      EXPECT_TRUE(p.empty()) << "the last knot has no right neighbour";
      continue;
    }
    ASSERT_EQ(p.size(), 1u);
    EXPECT_GT(distance(p[0].mean, trajectory.knot(k)), 1e-4);
  }
}

TEST(MotionPriors, SmoothnessSkipsKnotsWithoutTwoNeighbours) {
  const KnotTrajectory trajectory = constant_velocity({0.0, 0.1, 0.2});
  EXPECT_TRUE(smoothness_priors(trajectory, 0, 0, Vector6d::Ones()).empty());
  EXPECT_TRUE(smoothness_priors(trajectory, 2, 2, Vector6d::Ones()).empty());
  EXPECT_TRUE(smoothness_priors(trajectory, 2, 1, Vector6d::Ones()).empty()) << "an empty range";
  EXPECT_EQ(smoothness_priors(trajectory, 0, 2, Vector6d::Ones()).size(), 1u);
  EXPECT_TRUE(smoothness_priors(KnotTrajectory{}, 1, 5, Vector6d::Ones()).empty());
}

}  // namespace
}  // namespace e2egs::testing
