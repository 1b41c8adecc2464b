// ATE as evo_ape computes it, on hand-built trajectories whose answer is known.

#include "host/eval/trajectory_metrics.hpp"
#include "host/geometry/se3.hpp"
#include "tests/expect_input_error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace e2egs::testing {
namespace {

using host::Alignment;
using host::StampedPose;
using host::Trajectory;

// A non-planar loop with turning orientation, n poses `dt` apart.
Trajectory ground_truth(size_t n = 100, double dt = 0.05) {
  std::vector<StampedPose> poses;
  for (size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / static_cast<double>(n);
    const Eigen::Vector3d p(2.0 * std::cos(6.0 * s), 0.3 * std::sin(11.0 * s), 1.5 * std::sin(6.0 * s) + s);
    poses.push_back({1.0 + static_cast<double>(i) * dt,
                     host::make_pose(host::so3_exp(Eigen::Vector3d(0.1 * s, 6.0 * s, -0.2 * s)), p)});
  }
  return Trajectory(std::move(poses));
}

// Every pose mapped by p -> s R p + t, orientation by R: what a reconstruction in another frame
// and scale looks like.
Trajectory transformed(const Trajectory& t, double scale, const Eigen::Matrix3d& R, const Eigen::Vector3d& shift) {
  std::vector<StampedPose> poses;
  for (const StampedPose& p : t.poses())
    poses.push_back({p.t, host::make_pose(R * p.T_world_camera.linear(),
                                          scale * (R * p.T_world_camera.translation()) + shift)});
  return Trajectory(std::move(poses));
}

const Eigen::Matrix3d kR = host::so3_exp(Eigen::Vector3d(0.4, -1.1, 0.7));
const Eigen::Vector3d kShift(3.0, -1.0, 0.5);

TEST(Ate, RigidTransformVanishesAfterSe3Alignment) {
  const Trajectory gt = ground_truth();
  const Trajectory est = transformed(gt, 1.0, kR, kShift);
  const host::AteResult r = host::compute_ate(est, gt, {Alignment::Se3, 0.01});
  EXPECT_EQ(r.matched, gt.size());
  EXPECT_LT(r.rmse, 1e-9);
  EXPECT_LT(r.max, 1e-9);
  EXPECT_DOUBLE_EQ(r.scale, 1.0);
  // The alignment is the inverse transform, and it turns orientations too.
  EXPECT_LT((r.rotation - kR.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  for (size_t i = 0; i < gt.size(); ++i)
    EXPECT_LT((r.aligned_estimate[i].T_world_camera.matrix() - gt[i].T_world_camera.matrix()).cwiseAbs().maxCoeff(),
              1e-9);
  EXPECT_LT(r.rotation_max_deg, 1e-7);
  // Without alignment every orientation is kR off: the angle of kR itself.
  const host::AteResult raw = host::compute_ate(est, gt, {Alignment::None, 0.01});
  const double kR_angle_deg = Eigen::AngleAxisd(kR).angle() * 180.0 / std::numbers::pi;
  for (const host::PoseError& e : raw.errors) EXPECT_NEAR(e.rotation_error_deg, kR_angle_deg, 1e-9);
  EXPECT_NEAR(raw.rotation_rmse_deg, kR_angle_deg, 1e-9);
  EXPECT_EQ(raw.orientation_rmse_deg, raw.rotation_rmse_deg);  // no alignment: no turn of its own
  EXPECT_LT(r.orientation_max_deg, 1e-7);
}

// Orientations turned by one rotation the positions do not show (a camera mounted askew, or the
// turn about a straight path that the positions leave undetermined): evo's rotation errors are that
// turn's angle at every pose, the orientations' own alignment takes it out. With small per-pose
// errors on top it leaves those, to first order.
TEST(Ate, TheOrientationsOwnAlignmentTakesOutATurnThePositionsDoNotShow) {
  const Trajectory gt = ground_truth(60, 0.05);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n;
  std::vector<StampedPose> askew, noisy;
  double sum_sq = 0.0;
  for (const StampedPose& p : gt.poses()) {
    askew.push_back({p.t, host::make_pose(kR * p.T_world_camera.linear(), p.T_world_camera.translation())});
    const Eigen::Vector3d w = 1e-3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    sum_sq += w.squaredNorm();
    noisy.push_back(
        {p.t, host::make_pose(kR * p.T_world_camera.linear() * host::so3_exp(w), p.T_world_camera.translation())});
  }
  const double kR_angle_deg = Eigen::AngleAxisd(kR).angle() * 180.0 / std::numbers::pi;
  const host::AteResult r = host::compute_ate(Trajectory(askew), gt, {Alignment::Se3, 0.01});
  EXPECT_NEAR(r.rotation_rmse_deg, kR_angle_deg, 1e-7);
  EXPECT_NEAR(r.rotation_median_deg, kR_angle_deg, 1e-7);
  EXPECT_LT(r.orientation_max_deg, 1e-7);
  const host::AteResult noise = host::compute_ate(Trajectory(noisy), gt, {Alignment::Sim3, 0.01});
  const double noise_rms_deg = std::sqrt(sum_sq / 60.0) * 180.0 / std::numbers::pi;
  EXPECT_NEAR(noise.orientation_rmse_deg, noise_rms_deg, 0.05 * noise_rms_deg);
  EXPECT_NEAR(noise.rotation_rmse_deg, kR_angle_deg, 0.1);
}

// evo_ape --pose_relation angle_deg: each pose's error is the angle of R_gt^T R_est. Orientations
// turned about random axes by known angles, from 1e-7 rad (where arccos((trace - 1) / 2) would
// return 0 or 2.6e-6 degrees) to 170 degrees; the positions untouched, so that no alignment moves
// them and se3 gives the same angles.
TEST(Ate, RotationErrorsAreEachPosesAngleFromTheTruth) {
  const Trajectory gt = ground_truth(40, 0.05);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n;
  std::vector<double> angles;
  std::vector<StampedPose> turned;
  for (size_t i = 0; i < gt.size(); ++i) {
    const double angle = i == 0 ? 1e-7 : i == 1 ? 170.0 * std::numbers::pi / 180.0 : 0.01 * static_cast<double>(i);
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    // Right or left perturbation alike: the angle of R^T (R E) and of R^T (E R) is E's.
    const Eigen::Matrix3d E = host::so3_exp(angle * axis);
    const Eigen::Matrix3d R = gt[i].T_world_camera.linear();
    turned.push_back({gt[i].t, host::make_pose(i % 2 ? R * E : E * R, gt[i].T_world_camera.translation())});
    angles.push_back(angle * 180.0 / std::numbers::pi);
  }
  const Trajectory est(std::move(turned));
  for (Alignment a : {Alignment::None, Alignment::Se3}) {
    const host::AteResult r = host::compute_ate(est, gt, {a, 0.01});
    ASSERT_EQ(r.errors.size(), angles.size());
    for (size_t i = 0; i < angles.size(); ++i)
      EXPECT_NEAR(r.errors[i].rotation_error_deg, angles[i], 1e-9 * std::max(1.0, angles[i])) << i;
    EXPECT_NEAR(r.errors[0].rotation_error_deg, 1e-7 * 180.0 / std::numbers::pi, 1e-12);
    double sum = 0.0, sum_sq = 0.0;
    for (double d : angles) {
      sum += d;
      sum_sq += d * d;
    }
    std::vector<double> sorted = angles;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_NEAR(r.rotation_mean_deg, sum / 40.0, 1e-9);
    EXPECT_NEAR(r.rotation_rmse_deg, std::sqrt(sum_sq / 40.0), 1e-9);
    EXPECT_NEAR(r.rotation_median_deg, 0.5 * (sorted[19] + sorted[20]), 1e-9);
    EXPECT_NEAR(r.rotation_max_deg, 170.0, 1e-9);
    EXPECT_LT(r.rmse, 1e-12);  // the positions are the truth's
  }
}

TEST(Ate, NoAlignmentReportsTheRawPositionErrors) {
  const Trajectory gt = ground_truth();
  const Trajectory est = transformed(gt, 1.0, kR, kShift);
  const host::AteResult r = host::compute_ate(est, gt, {Alignment::None, 0.01});
  double sum_sq = 0, max = 0;
  for (size_t i = 0; i < gt.size(); ++i) {
    const double e = (gt[i].T_world_camera.translation() - est[i].T_world_camera.translation()).norm();
    EXPECT_NEAR(r.errors[i].error, e, 1e-12);
    EXPECT_EQ(r.errors[i].t_estimate, est[i].t);
    EXPECT_EQ(r.errors[i].t_groundtruth, gt[i].t);
    sum_sq += e * e;
    max = std::max(max, e);
  }
  EXPECT_NEAR(r.rmse, std::sqrt(sum_sq / static_cast<double>(gt.size())), 1e-12);
  EXPECT_NEAR(r.max, max, 1e-12);
  EXPECT_GT(r.rmse, 1.0);
}

TEST(Ate, SimilarityNeedsSim3) {
  const Trajectory gt = ground_truth();
  const double scale = 0.37;  // a monocular reconstruction in its own units
  const Trajectory est = transformed(gt, scale, kR, kShift);
  const host::AteResult sim3 = host::compute_ate(est, gt, {Alignment::Sim3, 0.01});
  EXPECT_LT(sim3.rmse, 1e-9);
  EXPECT_NEAR(sim3.scale, 1.0 / scale, 1e-9);
  const host::AteResult se3 = host::compute_ate(est, gt, {Alignment::Se3, 0.01});
  EXPECT_GT(se3.rmse, 0.1);
}

TEST(Ate, StatisticsAreNumpys) {
  // Four poses with errors 1, 2, 3, 4 along x (no alignment): mean 2.5, median 2.5 (even count),
  // population std sqrt(1.25).
  std::vector<StampedPose> g, e;
  const Eigen::Vector3d where[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 4; ++i) {
    g.push_back({i * 0.1, host::make_pose(Eigen::Matrix3d::Identity(), where[i])});
    e.push_back({i * 0.1, host::make_pose(Eigen::Matrix3d::Identity(), where[i] + Eigen::Vector3d(i + 1.0, 0, 0))});
  }
  const host::AteResult r = host::compute_ate(Trajectory(e), Trajectory(g), {Alignment::None, 0.01});
  EXPECT_DOUBLE_EQ(r.mean, 2.5);
  EXPECT_DOUBLE_EQ(r.median, 2.5);
  EXPECT_DOUBLE_EQ(r.min, 1.0);
  EXPECT_DOUBLE_EQ(r.max, 4.0);
  EXPECT_NEAR(r.stddev, std::sqrt(1.25), 1e-15);
  EXPECT_NEAR(r.rmse, std::sqrt(30.0 / 4.0), 1e-15);
}

TEST(Ate, NoiseOfKnownRms) {
  const Trajectory gt = ground_truth(400, 0.02);
  // Offsets of exactly sigma in random directions: every raw error is sigma.
  const double sigma = 0.02;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n;
  std::vector<StampedPose> noisy;
  for (const StampedPose& p : gt.poses()) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * sigma;
    noisy.push_back({p.t, host::make_pose(p.T_world_camera.linear(), p.T_world_camera.translation() + d)});
  }
  const Trajectory est(std::move(noisy));
  const host::AteResult raw = host::compute_ate(est, gt, {Alignment::None, 0.01});
  EXPECT_NEAR(raw.rmse, sigma, 1e-12);
  EXPECT_NEAR(raw.stddev, 0.0, 1e-9);
  // Alignment can only absorb the noise's mean and a little rotation: slightly below sigma.
  const host::AteResult aligned = host::compute_ate(est, gt, {Alignment::Se3, 0.01});
  EXPECT_LE(aligned.rmse, sigma + 1e-12);
  EXPECT_GT(aligned.rmse, 0.97 * sigma);
}

TEST(Ate, PosesBeyondMaxDtAreUnmatched) {
  const Trajectory gt = ground_truth(100, 0.05);
  // The second half of the estimate is 20 ms late: 20 ms from the nearest ground-truth stamp.
  std::vector<StampedPose> shifted;
  for (size_t i = 0; i < gt.size(); ++i) shifted.push_back({gt[i].t + (i >= 50 ? 0.02 : 0.004), gt[i].T_world_camera});
  const Trajectory est(std::move(shifted));
  const host::AteResult r = host::compute_ate(est, gt, {Alignment::Se3, 0.01});
  EXPECT_EQ(r.matched, 50u);
  EXPECT_LT(r.rmse, 1e-9);
  EXPECT_NEAR(r.errors.back().t_estimate, gt[49].t + 0.004, 1e-12);
  EXPECT_EQ(host::compute_ate(est, gt, {Alignment::Se3, 0.03}).matched, 100u);
}

TEST(Ate, TooFewMatchesOrDegeneratePositionsAreErrors) {
  const Trajectory gt = ground_truth(100, 0.05);
  std::vector<StampedPose> two = {gt[10], gt[20]};
  expect_error([&] { host::compute_ate(Trajectory(two), gt); }, {"only 2 pose(s) match", "at least 3"});
  std::vector<StampedPose> far;
  for (size_t i = 0; i < 10; ++i) far.push_back({100.0 + static_cast<double>(i), gt[i].T_world_camera});
  expect_error([&] { host::compute_ate(Trajectory(far), gt, {Alignment::None, 0.01}); },
               {"only 0 pose(s) match", "max_dt = 0.01"});
  // Positions on one line leave the rotation about it undetermined.
  std::vector<StampedPose> line_gt, line_est;
  for (int i = 0; i < 10; ++i) {
    line_gt.push_back({i * 0.1, host::make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 2.0 * i, 0))});
    line_est.push_back({i * 0.1, host::make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, i, 0))});
  }
  expect_error([&] { host::compute_ate(Trajectory(line_est), Trajectory(line_gt), {Alignment::Sim3, 0.01}); },
               {"collinear", "sim3"});
  EXPECT_NO_THROW(host::compute_ate(Trajectory(line_est), Trajectory(line_gt), {Alignment::None, 0.01}));
}

TEST(Ate, LengthsAndAlignmentNames) {
  std::vector<StampedPose> square;
  const Eigen::Vector3d corners[5] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 1, 2}};
  for (int i = 0; i < 5; ++i) square.push_back({i * 1.0, host::make_pose(Eigen::Matrix3d::Identity(), corners[i])});
  const Trajectory t(square);
  EXPECT_DOUBLE_EQ(host::path_length(t), 5.0);
  const host::AteResult r = host::compute_ate(t, t, {Alignment::Se3, 0.01});
  EXPECT_DOUBLE_EQ(r.groundtruth_length, 5.0);
  EXPECT_DOUBLE_EQ(r.matched_groundtruth_length, 5.0);
  for (Alignment a : {Alignment::None, Alignment::Se3, Alignment::Sim3})
    EXPECT_EQ(host::parse_alignment(host::alignment_name(a)), a);
  expect_error([] { host::parse_alignment("affine"); }, {"'affine'", "none, se3, sim3"});
}

}  // namespace
}  // namespace e2egs::testing
