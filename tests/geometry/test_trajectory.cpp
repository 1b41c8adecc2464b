#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::OutOfRange;
using host::Vector6d;
constexpr double kPi = std::numbers::pi;

double pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

Eigen::Isometry3d rz(double angle, const Eigen::Vector3d& t) {
  return host::make_pose(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(), t);
}

// A camera moving at constant body twist: T(t) = T_a * Exp(t * xi).
struct ConstantVelocity {
  Eigen::Isometry3d T_a = host::make_pose(host::so3_exp(Eigen::Vector3d(0.2, -0.4, 1.0)), Eigen::Vector3d(1, -2, 0.5));
  Vector6d xi = (Vector6d() << 0.3, -0.1, 0.8, 0.4, 0.2, -0.6).finished();  // per second
  Eigen::Isometry3d at(double t) const { return T_a * host::se3_exp(t * xi); }
};

TEST(Interpolation, EndpointsAreExact) {
  const Eigen::Isometry3d T0 = rz(0.3, {1, 2, 3});
  const Eigen::Isometry3d T1 = host::make_pose(host::so3_exp(Eigen::Vector3d(1.0, -2.0, 0.5)), {-4, 0, 2});
  EXPECT_EQ(pose_error(host::interpolate(T0, T1, 0.0), T0), 0.0);
  EXPECT_EQ(pose_error(host::interpolate(T0, T1, 1.0), T1), 0.0);
  EXPECT_LT(pose_error(host::interpolate(T0, T1, 1e-12), T0), 1e-11);
  EXPECT_LT(pose_error(host::interpolate(T0, T1, 1.0 - 1e-12), T1), 1e-11);
}

// A screw about the vertical axis through c = (1, 0, 0): a quarter turn while rising h. Half way
// it has turned an eighth about the same axis and risen h / 2. Written out without Exp or Log.
TEST(Interpolation, MidpointOfAScrewMotion) {
  const Eigen::Vector3d c(1, 0, 0);
  const double h = 0.8;
  auto screw = [&](double angle, double rise) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return host::make_pose(R, c - R * c + Eigen::Vector3d(0, 0, rise));  // p -> R (p - c) + c + rise z
  };
  const Eigen::Isometry3d start = host::make_pose(host::so3_exp(Eigen::Vector3d(0.1, 0.2, 0.3)), {0.5, -1, 2});
  // Applied in the start pose's frame: T(s) = start * screw(s).
  const Eigen::Isometry3d mid = host::interpolate(start, start * screw(kPi / 2, h), 0.5);
  EXPECT_LT(pose_error(mid, start * screw(kPi / 4, h / 2)), 1e-14);
  const Eigen::Isometry3d quarter = host::interpolate(start, start * screw(kPi / 2, h), 0.25);
  EXPECT_LT(pose_error(quarter, start * screw(kPi / 8, h / 4)), 1e-14);
  // Not the straight line: the midpoint's origin lies off the chord between the endpoints.
  const Eigen::Vector3d chord_mid = 0.5 * (Eigen::Vector3d::Zero() + screw(kPi / 2, h).translation());
  EXPECT_GT((screw(kPi / 4, h / 2).translation() - chord_mid).norm(), 0.1);
}

TEST(Interpolation, ReproducesConstantVelocityAndExtrapolatesIt) {
  const ConstantVelocity motion;
  for (double tau : {-0.5, 0.0, 0.1, 0.5, 0.9, 1.0, 1.7}) {
    EXPECT_LT(pose_error(host::interpolate(motion.at(0.4), motion.at(0.9), tau), motion.at(0.4 + 0.5 * tau)), 1e-13)
        << "tau " << tau;
  }
}

TEST(Trajectory, PoseAtFollowsConstantVelocityBetweenIrregularSamples) {
  const ConstantVelocity motion;
  host::Trajectory trajectory;
  const double times[] = {0.0, 0.05, 0.21, 0.22, 0.5, 0.93, 1.0};
  for (double t : times) trajectory.push_back({t, motion.at(t)});
  ASSERT_EQ(trajectory.size(), 7u);
  EXPECT_EQ(trajectory.start_time(), 0.0);
  EXPECT_EQ(trajectory.end_time(), 1.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const double t = u(rng);
    EXPECT_LT(pose_error(trajectory.pose_at(t), motion.at(t)), 1e-12) << "t " << t;
  }
  for (double t : times) EXPECT_EQ(pose_error(trajectory.pose_at(t), motion.at(t)), 0.0) << "t " << t;
}

TEST(Trajectory, PoseAtInterpolatesEachSegmentSeparately) {
  // Two segments with different twists: each time uses only its bracketing pair.
  host::Trajectory trajectory({{1.0, rz(0.0, {0, 0, 0})}, {2.0, rz(0.5, {1, 0, 0})}, {4.0, rz(0.5, {1, 2, 0})}});
  EXPECT_LT(pose_error(trajectory.pose_at(1.5), host::interpolate(trajectory[0].T_world_camera,
                                                                   trajectory[1].T_world_camera, 0.5)), 1e-15);
  EXPECT_LT(pose_error(trajectory.pose_at(3.0), rz(0.5, {1, 1, 0})), 1e-15);  // pure translation
  EXPECT_LT(pose_error(trajectory.pose_at(2.5), rz(0.5, {1, 0.5, 0})), 1e-15);
}

TEST(Trajectory, OutsideTheSpanThrowsClampsOrExtrapolates) {
  const ConstantVelocity motion;
  host::Trajectory trajectory({{1.0, motion.at(1.0)}, {1.5, motion.at(1.5)}, {2.0, motion.at(2.0)}});
  EXPECT_THROW(trajectory.pose_at(0.999), std::out_of_range);
  EXPECT_THROW(trajectory.pose_at(2.001), std::out_of_range);
  try {
    trajectory.pose_at(3.0);
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("[1.000000000, 2.000000000]"), std::string::npos) << e.what();
  }
  EXPECT_EQ(pose_error(trajectory.pose_at(0.0, OutOfRange::Clamp), motion.at(1.0)), 0.0);
  EXPECT_EQ(pose_error(trajectory.pose_at(9.0, OutOfRange::Clamp), motion.at(2.0)), 0.0);
  EXPECT_LT(pose_error(trajectory.pose_at(0.6, OutOfRange::Extrapolate), motion.at(0.6)), 1e-12);
  EXPECT_LT(pose_error(trajectory.pose_at(2.3, OutOfRange::Extrapolate), motion.at(2.3)), 1e-12);
  EXPECT_THROW(trajectory.pose_at(NAN, OutOfRange::Clamp), std::invalid_argument);

  const host::Trajectory single(std::vector<host::StampedPose>{{5.0, motion.at(5.0)}});
  EXPECT_EQ(pose_error(single.pose_at(5.0), motion.at(5.0)), 0.0);
  EXPECT_THROW(single.pose_at(5.1), std::out_of_range);
  EXPECT_EQ(pose_error(single.pose_at(7.0, OutOfRange::Extrapolate), motion.at(5.0)), 0.0);
  EXPECT_THROW(host::Trajectory().pose_at(0.0, OutOfRange::Clamp), std::out_of_range);
}

TEST(Trajectory, RejectsTimesThatDoNotIncrease) {
  EXPECT_THROW(host::Trajectory({{1.0, {}}, {1.0, {}}}), std::invalid_argument);
  EXPECT_THROW(host::Trajectory({{1.0, {}}, {0.5, {}}}), std::invalid_argument);
  EXPECT_THROW(host::Trajectory(std::vector<host::StampedPose>{{INFINITY, {}}}), std::invalid_argument);
  host::Trajectory t(std::vector<host::StampedPose>{{1.0, {}}});
  EXPECT_THROW(t.push_back({0.9, {}}), std::invalid_argument);
  EXPECT_EQ(t.times(), std::vector<double>{1.0});
}

// evo's rule written as it is in evo (argmin over every stamp), for comparison.
std::vector<std::pair<size_t, size_t>> evo_reference(const std::vector<double>& a, const std::vector<double>& b,
                                                     double max_dt) {
  const bool b_longer = b.size() > a.size();
  const auto& shorter = b_longer ? a : b;
  const auto& longer = b_longer ? b : a;
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t s = 0; s < shorter.size() && !longer.empty(); ++s) {
    size_t best = 0;
    for (size_t l = 1; l < longer.size(); ++l)
      if (std::abs(longer[l] - shorter[s]) < std::abs(longer[best] - shorter[s])) best = l;
    if (std::abs(longer[best] - shorter[s]) <= max_dt) pairs.emplace_back(b_longer ? s : best, b_longer ? best : s);
  }
  return pairs;
}

TEST(Associate, PairsJitteredStampsWithTheirTrueMatches) {
  // Ground truth at 100 Hz; an estimate every third stamp, jittered by up to 4 ms, with gaps.
  std::vector<double> truth, estimate;
  std::vector<size_t> expected_truth_index;
  for (size_t i = 0; i < 300; ++i) truth.push_back(10.0 + 0.01 * static_cast<double>(i));
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  for (size_t i = 0; i < 300; i += 3) {
    if (i >= 120 && i < 150) continue;  // a gap
    estimate.push_back(truth[i] + jitter(rng));
    expected_truth_index.push_back(i);
  }
  estimate.push_back(20.0);  // long after the ground truth ends: no partner within 10 ms

  const auto pairs = host::associate(estimate, truth, 0.01);
  ASSERT_EQ(pairs.size(), expected_truth_index.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].first, k);  // the estimate (shorter) is walked in order
    EXPECT_EQ(pairs[k].second, expected_truth_index[k]);
  }
  // Arguments swapped: the pairs are still (index into a, index into b).
  const auto swapped = host::associate(truth, estimate, 0.01);
  ASSERT_EQ(swapped.size(), pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) EXPECT_EQ(swapped[k], std::make_pair(pairs[k].second, pairs[k].first));
  // A tighter bound drops the pairs jittered further than it.
  const auto tight = host::associate(estimate, truth, 0.002);
  for (const auto& [e, t] : tight) EXPECT_LE(std::abs(estimate[e] - truth[t]), 0.002);
  EXPECT_LT(tight.size(), pairs.size());
  EXPECT_EQ(tight, evo_reference(estimate, truth, 0.002));
}

TEST(Associate, MatchesEvoIncludingTiesRepeatsAndEqualLengths) {
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> step(0, 3);
  for (int trial = 0; trial < 50; ++trial) {
    // Stamps on a 5 ms grid: exact ties between neighbours and repeated stamps are common.
    std::vector<double> a, b;
    double ta = 0.0, tb = 0.0;
    const size_t na = 5 + static_cast<size_t>(trial % 7), nb = 5 + static_cast<size_t>(trial % 5);
    for (size_t i = 0; i < na; ++i) a.push_back(ta += 0.005 * step(rng));
    for (size_t i = 0; i < nb; ++i) b.push_back(tb += 0.005 * step(rng) + 0.0025 * (trial % 2));
    for (double max_dt : {0.0, 0.0025, 0.01}) EXPECT_EQ(host::associate(a, b, max_dt), evo_reference(a, b, max_dt));
  }
  // Equal lengths: b is walked (evo's "second is not longer").
  const std::vector<double> a = {0.0, 1.0}, b = {0.1, 0.2};
  EXPECT_EQ(host::associate(a, b, 0.5), (std::vector<std::pair<size_t, size_t>>{{0, 0}, {0, 1}}));
  EXPECT_TRUE(host::associate({}, b, 1.0).empty());
  const std::vector<double> unsorted = {1.0, 0.0};
  EXPECT_THROW(host::associate(unsorted, b), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
