#include "host/eval/trajectory_metrics.hpp"

#include "host/io/input_error.hpp"

#include <Eigen/SVD>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace e2egs::host {
namespace {

std::string span_text(const Trajectory& trajectory) {
  if (trajectory.empty()) return "no poses";
  return fmt::format("{} poses over [{:.6f}, {:.6f}] s", trajectory.size(), trajectory.start_time(),
                     trajectory.end_time());
}

Eigen::Matrix3Xd positions(const std::vector<StampedPose>& poses) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(poses.size()));
  for (size_t i = 0; i < poses.size(); ++i) p.col(static_cast<Eigen::Index>(i)) = poses[i].T_world_camera.translation();
  return p;
}

// evo's guard before Umeyama: rank(cross-covariance) < 2 leaves a rotation undetermined. The rank
// uses numpy.linalg.matrix_rank's tolerance, largest singular value * 3 * machine epsilon.
bool degenerate(const Eigen::Matrix3Xd& estimate, const Eigen::Matrix3Xd& groundtruth) {
  const Eigen::Matrix3Xd x = estimate.colwise() - estimate.rowwise().mean();
  const Eigen::Matrix3Xd y = groundtruth.colwise() - groundtruth.rowwise().mean();
  const Eigen::Matrix3d sigma = y * x.transpose() / static_cast<double>(x.cols());
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(sigma).singularValues();
  const double tolerance = s.maxCoeff() * 3.0 * std::numeric_limits<double>::epsilon();
  return (s.array() > tolerance).count() < 2;
}

// numpy's statistics of one list of errors (std with ddof = 0).
struct ErrorStatistics {
  double rmse, mean, median, max, min, stddev;
};

ErrorStatistics error_statistics(const std::vector<double>& errors) {
  ErrorStatistics s;
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.stddev = std::sqrt(var / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  s.min = sorted.front();
  s.max = sorted.back();
  return s;
}

// The rotation angle of R_a^T R_b in degrees, through the quaternion (2 atan2(|v|, |w|)), which
// keeps its precision near 0 where evo's arccos((trace - 1) / 2) loses half the digits.
double angle_between_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond q(a.transpose() * b);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / std::numbers::pi;
}

// argmin over rotations R of sum_i |R A_i - B_i|_F^2: the polar factor of sum_i B_i A_i^T.
Eigen::Matrix3d chordal_alignment(const std::vector<StampedPose>& a, const std::vector<StampedPose>& b) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) m += b[i].T_world_camera.linear() * a[i].T_world_camera.linear().transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace

std::string_view alignment_name(Alignment alignment) {
  switch (alignment) {
    case Alignment::None: return "none";
    case Alignment::Se3: return "se3";
    case Alignment::Sim3: return "sim3";
  }
  return "?";
}

Alignment parse_alignment(std::string_view name) {
  for (Alignment a : {Alignment::None, Alignment::Se3, Alignment::Sim3})
    if (name == alignment_name(a)) return a;
  throw InputError(fmt::format("alignment '{}' is not one of none, se3, sim3", name));
}

double path_length(const Trajectory& trajectory) {
  double length = 0.0;
  for (size_t i = 1; i < trajectory.size(); ++i)
    length += (trajectory[i].T_world_camera.translation() - trajectory[i - 1].T_world_camera.translation()).norm();
  return length;
}

AteResult compute_ate(const Trajectory& estimate, const Trajectory& groundtruth, const AteOptions& options) {
  if (!(options.max_dt >= 0.0)) throw InputError(fmt::format("max_dt must be >= 0, got {}", options.max_dt));
  const std::vector<double> gt_times = groundtruth.times(), est_times = estimate.times();
  // Ground truth first, as evo_ape passes (traj_ref, traj_est): it decides which list is walked.
  const auto pairs = associate(gt_times, est_times, options.max_dt);
  if (pairs.size() < 3)
    throw InputError(fmt::format("only {} pose(s) match within max_dt = {} s (estimate: {}; ground truth: {}); "
                                 "ATE needs at least 3",
                                 pairs.size(), options.max_dt, span_text(estimate), span_text(groundtruth)));

  AteResult r;
  r.alignment = options.alignment;
  r.matched = pairs.size();
  std::vector<StampedPose> est;
  est.reserve(pairs.size());
  r.matched_groundtruth.reserve(pairs.size());
  for (const auto& [g, e] : pairs) {
    r.matched_groundtruth.push_back(groundtruth[g]);
    est.push_back(estimate[e]);
  }
  const Eigen::Matrix3Xd p_est = positions(est), p_gt = positions(r.matched_groundtruth);

  if (options.alignment != Alignment::None) {
    if (degenerate(p_est, p_gt))
      throw InputError(fmt::format("the {} matched positions are collinear or coincident: {} alignment is not "
                                   "determined (use --align none)",
                                   pairs.size(), alignment_name(options.alignment)));
    const Eigen::Matrix4d T = Eigen::umeyama(p_est, p_gt, options.alignment == Alignment::Sim3);
    // umeyama returns [s R, t; 0 1]; the columns of s R all have norm s.
    r.scale = options.alignment == Alignment::Sim3 ? T.block<3, 1>(0, 0).norm() : 1.0;
    r.rotation = T.topLeftCorner<3, 3>() / r.scale;
    r.translation = T.topRightCorner<3, 1>();
  }

  r.aligned_estimate.reserve(est.size());
  std::vector<double> errors, rotation_errors;
  errors.reserve(est.size());
  rotation_errors.reserve(est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = r.rotation * est[i].T_world_camera.linear();
    T.translation() = r.scale * (r.rotation * est[i].T_world_camera.translation()) + r.translation;
    r.aligned_estimate.push_back({est[i].t, T});
    const double e = (r.matched_groundtruth[i].T_world_camera.translation() - T.translation()).norm();
    const double angle = angle_between_deg(r.matched_groundtruth[i].T_world_camera.linear(), T.linear());
    errors.push_back(e);
    rotation_errors.push_back(angle);
    r.errors.push_back({est[i].t, r.matched_groundtruth[i].t, e, angle});
  }

  const ErrorStatistics position = error_statistics(errors), rotation = error_statistics(rotation_errors);
  r.rmse = position.rmse;
  r.mean = position.mean;
  r.median = position.median;
  r.max = position.max;
  r.min = position.min;
  r.stddev = position.stddev;
  r.rotation_rmse_deg = rotation.rmse;
  r.rotation_mean_deg = rotation.mean;
  r.rotation_median_deg = rotation.median;
  r.rotation_max_deg = rotation.max;

  r.orientation_rmse_deg = rotation.rmse;  // no alignment: no turn of its own
  r.orientation_max_deg = rotation.max;
  if (options.alignment != Alignment::None) {
    const Eigen::Matrix3d turn = chordal_alignment(est, r.matched_groundtruth);
    std::vector<double> orientation_errors;
    orientation_errors.reserve(est.size());
    for (size_t i = 0; i < est.size(); ++i)
      orientation_errors.push_back(
          angle_between_deg(r.matched_groundtruth[i].T_world_camera.linear(), turn * est[i].T_world_camera.linear()));
    const ErrorStatistics orientation = error_statistics(orientation_errors);
    r.orientation_rmse_deg = orientation.rmse;
    r.orientation_max_deg = orientation.max;
  }

  r.groundtruth_length = path_length(groundtruth);
  for (size_t i = 1; i < r.matched_groundtruth.size(); ++i)
    r.matched_groundtruth_length += (r.matched_groundtruth[i].T_world_camera.translation() -
                                     r.matched_groundtruth[i - 1].T_world_camera.translation())
                                        .norm();
  return r;
}

}  // namespace e2egs::host
