// The knot priors of host/pipeline/motion_priors.hpp: the precision from sigmas, and the
// smoothness prior's means, which must vanish on a constant-velocity trajectory (also with uneven
// knot spacing), sit on the neighbours' geodesic when a knot is moved off it, and skip knots
// without two neighbours.

#include "host/pipeline/motion_priors.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::KnotTrajectory;
using host::se3_exp;
using host::se3_log;
using host::Matrix6d;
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
  const Matrix6d P = motion_prior_precision(0.5, 0.02, 0.25);
  EXPECT_EQ(P, Matrix6d(P.diagonal().asDiagonal())) << "diagonal at flow stiffness 1";
  const Vector6d p = P.diagonal();
  const double sr = 0.25 * M_PI / 180.0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(p[i], 0.5 / (0.02 * 0.02));
    EXPECT_DOUBLE_EQ(p[3 + i], 0.5 / (sr * sr));
  }
  EXPECT_EQ(motion_prior_precision(0.0, 0.02, 0.25), Matrix6d::Zero());
  EXPECT_THROW(motion_prior_precision(-1.0, 0.02, 0.25), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.0, 0.25), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, -0.1), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(NAN, 0.02, 0.25), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, 0.25, -0.5, 3.0), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, 0.25, 0.5, 0.0), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, 0.25, INFINITY, 3.0), std::invalid_argument);
  EXPECT_THROW(motion_prior_precision(1.0, 0.02, 0.25, 0.5, NAN), std::invalid_argument);
}

// The energy of a knot offset by xi, 1/2 xi^T P xi, from the prior's definition: a pan and a step
// that move the image centre alike (flow) and their difference (parallax).
double energy(const Matrix6d& P, const Vector6d& xi) { return 0.5 * xi.dot(P * xi); }

TEST(MotionPriors, FlowStiffnessScalesOnlyTheMotionsThatMoveTheImageCentre) {
  const double weight = 0.5, st = 0.02, sr_deg = 0.25, d = 3.0, k = 0.1;
  const double sr = sr_deg * M_PI / 180.0;
  const Matrix6d iso = motion_prior_precision(weight, st, sr_deg);
  const Matrix6d P = motion_prior_precision(weight, st, sr_deg, k, d);
  EXPECT_LT((P - P.transpose()).norm(), 1e-9 * P.norm()) << "symmetric";
  // In the whitened coordinates z (xi_i = sigma_i z_i / sqrt(w)) the flow rho_x / d + theta_y lies
  // along (sigma_t / d, sigma_r) on (z_0, z_4); the parallax along (sigma_r, -sigma_t / d).
  const double a = st / d, b = sr, n = std::hypot(a, b);
  auto from_whitened = [&](int i0, double z0, int i1, double z1) {
    Vector6d xi = Vector6d::Zero();
    xi[i0] = z0 * (i0 < 3 ? st : sr) / std::sqrt(weight);
    xi[i1] = z1 * (i1 < 3 ? st : sr) / std::sqrt(weight);
    return xi;
  };
  const Vector6d flow_x = from_whitened(0, a / n, 4, b / n), parallax_x = from_whitened(0, b / n, 4, -a / n);
  const Vector6d flow_y = from_whitened(1, a / n, 3, -b / n), parallax_y = from_whitened(1, b / n, 3, a / n);
  // The flow vectors move the image centre (rho_x / d + theta_y != 0), the parallax ones do not.
  EXPECT_GT(std::abs(flow_x[0] / d + flow_x[4]), 1e-3);
  EXPECT_NEAR(parallax_x[0] / d + parallax_x[4], 0.0, 1e-15);
  EXPECT_NEAR(parallax_y[1] / d - parallax_y[3], 0.0, 1e-15);
  for (const Vector6d& xi : {flow_x, flow_y}) {
    EXPECT_NEAR(energy(iso, xi), 0.5, 1e-12);
    EXPECT_NEAR(energy(P, xi), 0.5 * k, 1e-12);
  }
  for (const Vector6d& xi : {parallax_x, parallax_y}) EXPECT_NEAR(energy(P, xi), 0.5, 1e-12);
  // Forward translation and roll keep their stiffness; flow and parallax stay uncoupled.
  for (int i : {2, 5}) {
    Vector6d xi = Vector6d::Zero();
    xi[i] = 1e-3;
    EXPECT_NEAR(energy(P, xi), energy(iso, xi), 1e-12 * energy(iso, xi));
  }
  EXPECT_NEAR(flow_x.dot(P * parallax_x), 0.0, 1e-9);
  EXPECT_NEAR(flow_y.dot(P * parallax_y), 0.0, 1e-9);
  // Stiffness 0 leaves the flows free (positive semi-definite), 1 is the diagonal prior.
  const Matrix6d free = motion_prior_precision(weight, st, sr_deg, 0.0, d);
  EXPECT_NEAR(energy(free, flow_x), 0.0, 1e-12);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Matrix6d>(free).eigenvalues().minCoeff(), -1e-9 * free.norm());
  EXPECT_EQ(motion_prior_precision(weight, st, sr_deg, 1.0, d), iso);
}

TEST(MotionPriors, SmoothnessMeansVanishAtConstantVelocity) {
  // Uneven spacing: the mean must sit at the knot's time fraction, not half-way.
  const KnotTrajectory trajectory = constant_velocity({0.0, 0.05, 0.15, 0.2, 0.35});
  const Matrix6d precision = Vector6d::Constant(3.0).asDiagonal();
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
  const auto priors = smoothness_priors(trajectory, 2, 2, Matrix6d::Identity());
  ASSERT_EQ(priors.size(), 1u);
  EXPECT_EQ(priors[0].knot, 2u);
  // Knots 1 and 3 are unmoved, so the mean is where knot 2 was, and xi = Log(T mean^-1) the kick.
  EXPECT_LT(distance(priors[0].mean, on_path), 1e-12);
  EXPECT_LT((se3_log(trajectory.knot(2) * priors[0].mean.inverse(Eigen::Isometry)) - kick).norm(), 1e-12);
  // Knot 1's mean moves with knot 2 (its right neighbour); knot 3, the last, gets no prior.
  for (size_t k : {size_t{1}, size_t{3}}) {
    const auto p = smoothness_priors(trajectory, k, k, Matrix6d::Identity());
    if (k == 3) {
      EXPECT_TRUE(p.empty()) << "the last knot has no right neighbour";
      continue;
    }
    ASSERT_EQ(p.size(), 1u);
    EXPECT_GT(distance(p[0].mean, trajectory.knot(k)), 1e-4);
  }
}

// Below 1 the cross stiffness loosens the translation across the direction of travel (the
// neighbours' step in the camera frame) and keeps it along it; rotations keep theirs.
TEST(MotionPriors, SmoothnessCrossStiffnessLoosensOnlyTheHeading) {
  const KnotTrajectory trajectory = constant_velocity({0.0, 0.1, 0.2, 0.3});
  const Matrix6d precision = motion_prior_precision(1.0, 0.01, 0.2);
  const auto same = smoothness_priors(trajectory, 1, 2, precision, 1.0);
  ASSERT_EQ(same.size(), 2u);
  for (const auto& p : same) EXPECT_EQ(p.precision, precision) << "1 is the plain prior, bit for bit";

  const double c = 0.25;
  const auto loose = smoothness_priors(trajectory, 1, 2, precision, c);
  ASSERT_EQ(loose.size(), 2u);
  for (const auto& p : loose) {
    const Eigen::Vector3d d =
        (trajectory.knot(p.knot + 1) * trajectory.knot(p.knot - 1).inverse(Eigen::Isometry)).translation().normalized();
    const Eigen::Vector3d across = d.unitOrthogonal(), other = d.cross(across);
    const double stiff = precision(0, 0);
    const Eigen::Matrix3d T = p.precision.topLeftCorner<3, 3>();
    EXPECT_NEAR(d.dot(T * d), stiff, 1e-9 * stiff) << "knot " << p.knot << ": the speed as stiff as before";
    EXPECT_NEAR(across.dot(T * across), c * stiff, 1e-9 * stiff);
    EXPECT_NEAR(other.dot(T * other), c * stiff, 1e-9 * stiff);
    EXPECT_NEAR(d.dot(T * across), 0.0, 1e-9 * stiff);
    const Eigen::Matrix3d rotation = p.precision.bottomRightCorner<3, 3>(), before = precision.bottomRightCorner<3, 3>();
    EXPECT_EQ(rotation, before);
    const Eigen::Matrix3d coupling = p.precision.topRightCorner<3, 3>();
    EXPECT_TRUE(coupling.isZero(0.0));
  }
  EXPECT_THROW(smoothness_priors(trajectory, 1, 2, precision, -0.1), std::invalid_argument);
  EXPECT_THROW(smoothness_priors(trajectory, 1, 2, precision, std::nan("")), std::invalid_argument);
}

TEST(MotionPriors, SmoothnessSkipsKnotsWithoutTwoNeighbours) {
  const KnotTrajectory trajectory = constant_velocity({0.0, 0.1, 0.2});
  EXPECT_TRUE(smoothness_priors(trajectory, 0, 0, Matrix6d::Identity()).empty());
  EXPECT_TRUE(smoothness_priors(trajectory, 2, 2, Matrix6d::Identity()).empty());
  EXPECT_TRUE(smoothness_priors(trajectory, 2, 1, Matrix6d::Identity()).empty()) << "an empty range";
  EXPECT_EQ(smoothness_priors(trajectory, 0, 2, Matrix6d::Identity()).size(), 1u);
  EXPECT_TRUE(smoothness_priors(KnotTrajectory{}, 1, 5, Matrix6d::Identity()).empty());
}

}  // namespace
}  // namespace e2egs::testing
