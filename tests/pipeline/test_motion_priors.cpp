// The knot priors of host/pipeline/motion_priors.hpp: the precision from sigmas, and the
// smoothness prior's means, which must vanish on a constant-velocity trajectory (also with uneven
// knot spacing), sit on the neighbours' geodesic when a knot is moved off it, and skip knots
// without two neighbours.

#include "host/pipeline/motion_priors.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace e2egs::testing {
namespace {

using host::KnotTrajectory;
using host::se3_exp;
using host::se3_log;
using host::Matrix6d;
using host::Vector6d;
using host::pipeline::motion_prior_precision;
using host::pipeline::smoothness_priors;
using host::pipeline::SmoothingReach;
using host::pipeline::roll_decayed_step;
using host::pipeline::rotation_trend_step;
using host::pipeline::roll_scaled_precision;
using host::pipeline::speed_held_precision;

const SmoothingReach kGeodesic{1, 1, 1}, kCubic{2, 2, 2};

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


// Reach 2: the mean lies on the cubic through two knots either side (a quadratic at the path's
// ends), so a path accelerating smoothly is left where it is, where the geodesic mean of reach 1
// pulls it straight. Pure translations, rotations about one axis and constant velocities compose
// exactly in the tangent space, so the means must match to rounding.
TEST(MotionPriors, SmoothnessReachTwoLeavesAnAcceleratingPathAlone) {
  const std::vector<double> times{0.0, 0.05, 0.15, 0.2, 0.3, 0.34};
  Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
  T0.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  auto cubic = [](double t) { return 0.4 * t - 1.5 * t * t + 2.0 * t * t * t; };
  KnotTrajectory translating, turning;
  for (double t : times) {
    Vector6d step = Vector6d::Zero();
    step.head<3>() = Eigen::Vector3d(1.0, -0.5, 0.25) * cubic(t);
    translating.add_knot(t, se3_exp(step) * T0);
    Vector6d turn = Vector6d::Zero();
    turn.tail<3>() = Eigen::Vector3d(0.2, 1.0, -0.4).normalized() * cubic(t);
    turning.add_knot(t, se3_exp(turn) * T0);
  }
  for (const KnotTrajectory* trajectory : {&translating, &turning}) {
    const auto cubic_means = smoothness_priors(*trajectory, 0, trajectory->size() - 1, Matrix6d::Identity(), 1.0, kCubic);
    const auto geodesic = smoothness_priors(*trajectory, 0, trajectory->size() - 1, Matrix6d::Identity(), 1.0, kGeodesic);
    ASSERT_EQ(cubic_means.size(), 4u) << "knots 1-4; 1 and 4 on quadratics, which a cubic path does not fit";
    for (size_t i = 1; i + 1 < cubic_means.size(); ++i) {
      EXPECT_EQ(cubic_means[i].knot, i + 1);
      EXPECT_LT(distance(cubic_means[i].mean, trajectory->knot(i + 1)), 1e-12) << "knot " << i + 1;
      EXPECT_GT(distance(geodesic[i].mean, trajectory->knot(i + 1)), 1e-4) << "reach 1 pulls knot " << i + 1;
    }
  }
  // A quadratic path is fitted at the ends too.
  KnotTrajectory quadratic;
  for (double t : times) {
    Vector6d step = Vector6d::Zero();
    step.head<3>() = Eigen::Vector3d(0.3, 0.1, -0.2) * (t - 2.0 * t * t);
    quadratic.add_knot(t, se3_exp(step) * T0);
  }
  for (const auto& p : smoothness_priors(quadratic, 0, quadratic.size() - 1, Matrix6d::Identity(), 1.0, kCubic))
    EXPECT_LT(distance(p.mean, quadratic.knot(p.knot)), 1e-12) << "knot " << p.knot;
  // A constant velocity (rotation and translation together) stays exact.
  const KnotTrajectory uniform = constant_velocity(times);
  for (const auto& p : smoothness_priors(uniform, 0, uniform.size() - 1, Matrix6d::Identity(), 1.0, kCubic))
    EXPECT_LT(distance(p.mean, uniform.knot(p.knot)), 1e-12) << "knot " << p.knot;
}

TEST(MotionPriors, SmoothnessReachTwoFallsBackAndRejectsOtherReaches) {
  // Three knots: the middle one has only its two neighbours, so reach 2 is the geodesic, bit for bit.
  KnotTrajectory trajectory = constant_velocity({0.0, 0.1, 0.25});
  Vector6d kick;
  kick << 0.01, 0.02, -0.01, 0.003, -0.002, 0.004;
  trajectory.set_knot(2, se3_exp(kick) * trajectory.knot(2));
  const auto one = smoothness_priors(trajectory, 0, 2, Matrix6d::Identity(), 1.0, kGeodesic);
  const auto two = smoothness_priors(trajectory, 0, 2, Matrix6d::Identity(), 1.0, kCubic);
  ASSERT_EQ(one.size(), 1u);
  ASSERT_EQ(two.size(), 1u);
  EXPECT_TRUE(one[0].mean.matrix() == two[0].mean.matrix());
  EXPECT_TRUE(smoothness_priors(trajectory, 0, 2, Matrix6d::Identity()).front().mean.matrix() == one[0].mean.matrix())
      << "reach 1 is the default";
  for (const SmoothingReach bad : {SmoothingReach{0, 1, 1}, SmoothingReach{3, 1, 1}, SmoothingReach{1, 0, 1},
                                   SmoothingReach{1, 1, 3}})
    EXPECT_THROW(smoothness_priors(trajectory, 0, 2, Matrix6d::Identity(), 1.0, bad), std::invalid_argument);
}

// The speed (the translation along the neighbours' step) at reach 1, the rest at 2: each knot gets
// the speed held to the geodesic and everything else to the cubic; the precisions add up to the whole.
TEST(MotionPriors, SmoothnessSpeedReachHoldsOnlyTheSpeedToTheGeodesic) {
  const std::vector<double> times{0.0, 0.05, 0.1, 0.15, 0.2, 0.25};
  KnotTrajectory trajectory;
  for (double t : times) {
    Vector6d step = Vector6d::Zero();
    step.head<3>() = Eigen::Vector3d(0.9 * t + 0.8 * t * t, 0.6 * t * t, 0.1 * t);  // accelerating and curving
    trajectory.add_knot(t, se3_exp(step));
  }
  const Matrix6d precision = motion_prior_precision(1.0, 0.01, 0.2);
  const auto cubic = smoothness_priors(trajectory, 2, 3, precision, 1.0, kCubic);
  const auto geodesic = smoothness_priors(trajectory, 2, 3, precision, 1.0, kGeodesic);
  const auto split = smoothness_priors(trajectory, 2, 3, precision, 1.0, SmoothingReach{2, 1, 2});
  ASSERT_EQ(cubic.size(), 2u);
  ASSERT_EQ(split.size(), 4u) << "two priors a knot";
  for (size_t i = 0; i < 2; ++i) {
    const auto& speed = split[2 * i];
    const auto& rest = split[2 * i + 1];
    const size_t k = cubic[i].knot;
    EXPECT_EQ(speed.knot, k);
    EXPECT_EQ(rest.knot, k);
    EXPECT_LT(distance(speed.mean, geodesic[i].mean), 1e-15);
    EXPECT_LT(distance(rest.mean, cubic[i].mean), 1e-15);
    const Eigen::Vector3d d =
        (trajectory.knot(k + 1) * trajectory.knot(k - 1).inverse(Eigen::Isometry)).translation().normalized();
    const double stiff = precision(0, 0);
    const Eigen::Matrix3d S = speed.precision.topLeftCorner<3, 3>(), R = rest.precision.topLeftCorner<3, 3>();
    EXPECT_NEAR(d.dot(S * d), stiff, 1e-9 * stiff) << "the speed part holds the step's direction";
    EXPECT_NEAR((S * d.unitOrthogonal()).norm(), 0.0, 1e-9 * stiff);
    EXPECT_NEAR((R * d).norm(), 0.0, 1e-9 * stiff) << "the rest leaves it";
    EXPECT_TRUE(speed.precision.bottomRows<3>().isZero(0.0)) << "rotations are the rest's";
    const Eigen::Matrix3d rest_rotation = rest.precision.bottomRightCorner<3, 3>();
    EXPECT_TRUE(rest_rotation == Eigen::Matrix3d(precision.bottomRightCorner<3, 3>()));
    EXPECT_LT((speed.precision + rest.precision - precision).norm(), 1e-9 * stiff);
    // The knot sits on the cubic, so only the speed part pulls, and only along d.
    const Vector6d pull_rest = rest.precision * se3_log(trajectory.knot(k) * rest.mean.inverse(Eigen::Isometry));
    EXPECT_LT(pull_rest.norm(), 1e-9 * stiff);
  }
  // The rotation apart: the translation's prior (speed and heading) on the geodesic, the rotation's on the cubic.
  const auto turning = smoothness_priors(trajectory, 2, 2, precision, 1.0, SmoothingReach{1, 1, 2});
  ASSERT_EQ(turning.size(), 2u);
  EXPECT_LT(distance(turning[0].mean, geodesic[0].mean), 1e-15);
  EXPECT_LT(distance(turning[1].mean, cubic[0].mean), 1e-15);
  const Matrix6d translation_part = turning[0].precision, rotation_part = turning[1].precision;
  EXPECT_TRUE(Eigen::Matrix3d(translation_part.topLeftCorner<3, 3>()) == Eigen::Matrix3d(precision.topLeftCorner<3, 3>()));
  EXPECT_TRUE(translation_part.bottomRows<3>().isZero(0.0));
  EXPECT_TRUE(rotation_part.topRows<3>().isZero(0.0));
  // A knot whose neighbours coincide has no direction of travel: its whole translation takes the heading's reach.
  KnotTrajectory still = trajectory;
  still.set_knot(3, still.knot(1));
  const auto held = smoothness_priors(still, 2, 2, precision, 1.0, SmoothingReach{2, 1, 2});
  ASSERT_EQ(held.size(), 1u);
  EXPECT_TRUE(held[0].precision == precision);
}

// Tracking's prior with the heading and the rotation loosened: the speed (the translation along the
// step) as stiff as before, the heading scaled by h, the rotation by r; both 1 or no step: the
// precision itself.
TEST(MotionPriors, SpeedHeldPrecisionLoosensAllButTheSpeed) {
  const Matrix6d precision = motion_prior_precision(0.01, 0.01, 0.2);
  const Eigen::Vector3d step(-0.03, 0.004, 0.012);
  EXPECT_TRUE(speed_held_precision(precision, step, 1.0, 1.0) == precision);
  EXPECT_TRUE(speed_held_precision(precision, Eigen::Vector3d::Zero(), 0.3, 0.5) == precision);
  const double s = 0.3, r = 0.7;
  const Matrix6d P = speed_held_precision(precision, step, s, r);
  const Eigen::Vector3d d = step.normalized(), across = d.unitOrthogonal(), other = d.cross(across);
  const double stiff = precision(0, 0), turn = precision(3, 3);
  Vector6d v = Vector6d::Zero();
  v.head<3>() = d;
  EXPECT_NEAR(v.dot(P * v), stiff, 1e-9 * stiff) << "the speed";
  for (const Eigen::Vector3d& a : {across, other}) {
    v.head<3>() = a;
    EXPECT_NEAR(v.dot(P * v), s * stiff, 1e-9 * stiff) << "the heading";
  }
  for (int axis = 3; axis < 6; ++axis) EXPECT_NEAR(P(axis, axis), r * turn, 1e-9 * turn) << "rotation axis " << axis;
  EXPECT_TRUE((P.topRightCorner<3, 3>().isZero(0.0)));
  EXPECT_THROW(speed_held_precision(precision, step, -1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(speed_held_precision(precision, step, 1.0, std::nan("")), std::invalid_argument);
}

// The roll apart: B P B with B = diag(1, 1, 1, 1, 1, sqrt(s)), on a precision with cross terms (flow
// stiffness != 1 couples rho and theta), so that only the roll's row and column change.
TEST(MotionPriors, RollScaledPrecisionScalesOnlyTheRoll) {
  const Matrix6d precision = motion_prior_precision(1.0, 0.01, 0.2, 0.25, 3.5);
  EXPECT_TRUE(roll_scaled_precision(precision, 1.0) == precision);
  const double s = 0.09;
  const Matrix6d P = roll_scaled_precision(precision, s);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) {
      const double factor = (r == 5 ? std::sqrt(s) : 1.0) * (c == 5 ? std::sqrt(s) : 1.0);
      EXPECT_NEAR(P(r, c), factor * precision(r, c), 1e-12 * precision.norm()) << r << ", " << c;
    }
  EXPECT_NEAR(P(5, 5), s * precision(5, 5), 1e-9 * precision(5, 5));
  EXPECT_TRUE(roll_scaled_precision(precision, 0.0).row(5).isZero(0.0)) << "0 leaves the roll free";
  EXPECT_THROW(roll_scaled_precision(precision, -0.5), std::invalid_argument);
  EXPECT_THROW(roll_scaled_precision(precision, std::nan("")), std::invalid_argument);
}

// The roll's own reach: a path that rolls about the optical axis with a cubic in time while it
// moves along that axis at constant speed (a screw, so the tangent space holds it exactly). The
// geodesic prior pulls its knots; with the roll on the cubic and the rest on the geodesic nothing
// pulls, the two parts add up to the whole precision, and the roll part holds theta_z alone. Roll
// reach 0 is the rotation's, bit for bit.
TEST(MotionPriors, SmoothnessRollReachHoldsOnlyTheRollToItsMean) {
  const std::vector<double> times{0.0, 0.05, 0.1, 0.15, 0.2, 0.25};
  KnotTrajectory trajectory;
  for (double t : times) {
    Vector6d xi = Vector6d::Zero();
    xi[2] = 0.5 * t;
    xi[5] = 0.3 * t + 4.0 * t * t - 3.0 * t * t * t;
    trajectory.add_knot(t, se3_exp(xi));
  }
  const Matrix6d precision = motion_prior_precision(1.0, 0.01, 0.2);
  const double stiff = precision(5, 5);
  auto pull = [&](const host::TrainingStepSettings::PosePrior& p) {
    return Vector6d(p.precision * se3_log(trajectory.knot(p.knot) * p.mean.inverse(Eigen::Isometry)));
  };
  const auto geodesic = smoothness_priors(trajectory, 2, 3, precision, 1.0, kGeodesic);
  ASSERT_EQ(geodesic.size(), 2u);
  for (const auto& p : geodesic) EXPECT_GT(pull(p).norm(), 1e-3 * stiff) << "the geodesic pulls knot " << p.knot;
  const auto split = smoothness_priors(trajectory, 2, 3, precision, 1.0, SmoothingReach{1, 1, 1, 2});
  ASSERT_EQ(split.size(), 4u) << "two priors a knot";
  for (size_t i = 0; i < 2; ++i) {
    const auto& rest = split[2 * i];
    const auto& roll = split[2 * i + 1];
    EXPECT_LT(distance(rest.mean, geodesic[i].mean), 1e-15);
    EXPECT_TRUE(rest.precision.row(5).isZero(0.0) && rest.precision.col(5).isZero(0.0));
    EXPECT_NEAR(roll.precision(5, 5), stiff, 1e-9 * stiff);
    EXPECT_NEAR(roll.precision.norm(), stiff, 1e-9 * stiff) << "the roll part holds theta_z alone";
    EXPECT_LT((rest.precision + roll.precision - precision).norm(), 1e-9 * stiff);
    EXPECT_LT(pull(rest).norm() + pull(roll).norm(), 1e-6 * stiff) << "knot " << roll.knot;
  }
  const auto same = smoothness_priors(trajectory, 2, 3, precision, 1.0, SmoothingReach{2, 1, 2, 0});
  const auto explicit_roll = smoothness_priors(trajectory, 2, 3, precision, 1.0, SmoothingReach{2, 1, 2, 2});
  ASSERT_EQ(same.size(), explicit_roll.size());
  for (size_t i = 0; i < same.size(); ++i) {
    EXPECT_TRUE(same[i].precision == explicit_roll[i].precision);
    EXPECT_TRUE(same[i].mean.matrix() == explicit_roll[i].mean.matrix());
  }
  EXPECT_THROW(smoothness_priors(trajectory, 2, 3, precision, 1.0, SmoothingReach{1, 1, 1, 3}), std::invalid_argument);
}

// Tracking's seed with a decaying roll: the rotation vector's optical-axis part scales by 1 - d, its
// other parts and the translation stay, and 0 is the step itself, bit for bit.
TEST(MotionPriors, RollDecayedStepScalesOnlyTheRollRate) {
  Vector6d xi;
  xi << 0.03, -0.01, 0.02, 0.004, -0.011, 0.006;
  const Eigen::Isometry3d step = se3_exp(xi);
  const Eigen::Isometry3d same = roll_decayed_step(step, 0.0);
  EXPECT_TRUE(same.matrix() == step.matrix());
  const Eigen::AngleAxisd before(step.rotation());
  const Eigen::Vector3d theta = before.angle() * before.axis();
  for (double d : {0.1, 0.5, 1.0}) {
    const Eigen::Isometry3d decayed = roll_decayed_step(step, d);
    const Eigen::AngleAxisd after(decayed.rotation());
    const Eigen::Vector3d phi = after.angle() * after.axis();
    EXPECT_NEAR(phi.x(), theta.x(), 1e-15) << d;
    EXPECT_NEAR(phi.y(), theta.y(), 1e-15) << d;
    EXPECT_NEAR(phi.z(), (1.0 - d) * theta.z(), 1e-15) << d;
    EXPECT_TRUE(decayed.translation() == step.translation()) << d;
    EXPECT_NEAR((decayed.rotation() * decayed.rotation().transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  }
  // A pure roll decays to the identity rotation at d = 1.
  Vector6d roll = Vector6d::Zero();
  roll[5] = 0.01;
  EXPECT_NEAR((roll_decayed_step(se3_exp(roll), 1.0).rotation() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  EXPECT_THROW(roll_decayed_step(step, -0.1), std::invalid_argument);
  EXPECT_THROW(roll_decayed_step(step, 1.5), std::invalid_argument);
  EXPECT_THROW(roll_decayed_step(step, std::nan("")), std::invalid_argument);
}

// Tracking's seed with the rotation rate's trend: on knots turning at a constant angular
// acceleration about a fixed camera axis, fraction 1 predicts the next step's rotation to rounding;
// a fraction scales the carried change, the translation stays, and 0 is the step itself, bit for bit.
TEST(MotionPriors, RotationTrendStepContinuesAConstantAngularAcceleration) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.9, 0.3).normalized();
  const Eigen::Vector3d rho(0.031, -0.004, 0.012);
  const double rate = 0.009, acceleration = 0.0007;  // radians per knot interval, and its change per interval
  std::vector<Eigen::Isometry3d> knots{Eigen::Isometry3d::Identity()};
  for (int k = 1; k <= 12; ++k) {
    Vector6d xi;
    xi << rho, (rate + acceleration * k) * axis;
    knots.push_back(se3_exp(xi) * knots.back());  // T_k = Exp(xi_k) T_{k-1}, xi_k's rotation in camera k's frame
  }
  const auto step_to = [&](size_t k) { return se3_log(knots[k] * knots[k - 1].inverse(Eigen::Isometry)); };
  for (uint32_t chunks : {1u, 3u, 6u}) {
    const size_t k = 12;  // predict knot k's step from the steps ending at knots k - 1 and k - 1 - chunks
    const Vector6d predicted = rotation_trend_step(step_to(k - 1), step_to(k - 1 - chunks), 1.0, chunks);
    const Vector6d truth = step_to(k);
    EXPECT_NEAR((predicted.tail<3>() - truth.tail<3>()).norm(), 0.0, 1e-12) << chunks;
    EXPECT_TRUE(predicted.head<3>() == step_to(k - 1).head<3>()) << chunks;
    // Constant velocity (the step before) misses by one interval's change of the rate.
    EXPECT_NEAR((step_to(k - 1).tail<3>() - truth.tail<3>()).norm(), acceleration, 1e-12);
    const Vector6d half = rotation_trend_step(step_to(k - 1), step_to(k - 1 - chunks), 0.5, chunks);
    EXPECT_NEAR((half.tail<3>() - (step_to(k - 1).tail<3>() + 0.5 * acceleration * axis)).norm(), 0.0, 1e-12);
  }
  Vector6d xi;
  xi << 0.03, -0.01, 0.02, 0.004, -0.011, 0.006;
  Vector6d earlier;
  earlier << -0.02, 0.05, 0.01, 0.001, 0.002, -0.003;
  EXPECT_TRUE(rotation_trend_step(xi, earlier, 0.0, 6) == xi);
  EXPECT_THROW(rotation_trend_step(xi, earlier, -0.1, 6), std::invalid_argument);
  EXPECT_THROW(rotation_trend_step(xi, earlier, std::nan(""), 6), std::invalid_argument);
  EXPECT_THROW(rotation_trend_step(xi, earlier, std::numeric_limits<double>::infinity(), 6), std::invalid_argument);
  EXPECT_THROW(rotation_trend_step(xi, earlier, 1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
