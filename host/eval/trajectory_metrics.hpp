#pragma once
// Absolute trajectory error as evo's `evo_ape` computes it: associate the estimate with the ground
// truth by timestamp, align the estimate's positions to the ground truth's with Umeyama's method,
// and take statistics of the per-pose position errors (evo's default, the translation part) and of
// the per-pose rotation angles (`--pose_relation angle_deg`, under the same alignment).
//
// Alignment follows evo's PoseTrajectory3D.align: Eigen::umeyama(estimate positions, ground-truth
// positions) gives s, R, t with p_gt ~ s R p_est + t; every estimate pose is mapped to
// T' = [R t; 0 1] * [R_est s p_est; 0 1]. `None` compares the poses as given. Statistics are numpy's
// (std is the population standard deviation, ddof = 0), as evo reports them.

#include "host/geometry/trajectory.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <string_view>
#include <vector>

namespace e2egs::host {

enum class Alignment {
  None,  // evo_ape without -a
  Se3,   // -a: rotation and translation
  Sim3,  // -as: rotation, translation and scale (monocular methods have no metric scale)
};

// "none", "se3", "sim3"; parse_alignment throws InputError naming the accepted values.
std::string_view alignment_name(Alignment alignment);
Alignment parse_alignment(std::string_view name);

struct AteOptions {
  Alignment alignment = Alignment::Sim3;
  double max_dt = 0.01;  // seconds; evo's --t_max_diff default
};

struct PoseError {
  double t_estimate = 0.0;
  double t_groundtruth = 0.0;
  double error = 0.0;  // |p_gt - p_aligned estimate|, trajectory units (metres for the datasets)
  double rotation_error_deg = 0.0;  // the angle of R_gt^T R_aligned estimate, degrees
};

struct AteResult {
  Alignment alignment = Alignment::Sim3;
  size_t matched = 0;  // associated pose pairs
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0, min = 0.0, stddev = 0.0;  // evo: "std"
  // The same statistics of the rotation errors, degrees. The alignment's rotation turns the
  // estimate's orientations as well as its positions, as evo aligns the whole pose; it is chosen
  // for the positions alone, and on a nearly straight path its turn about the path is barely
  // determined by them (the tiny room: 33 degrees off the turn that matches the orientations), so
  // these errors can be mostly the alignment's.
  double rotation_rmse_deg = 0.0, rotation_mean_deg = 0.0, rotation_median_deg = 0.0, rotation_max_deg = 0.0;
  // The rotation errors after the turn that best matches the orientations alone (the chordal mean,
  // argmin over R of sum |R R_est - R_gt|_F^2), applied instead of the positions' alignment's
  // rotation: the error of the orientation path's shape. Alignment::None: the raw errors.
  double orientation_rmse_deg = 0.0, orientation_max_deg = 0.0;
  // The alignment applied to the estimate: p -> scale * rotation * p + translation.
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::vector<PoseError> errors;  // one per matched pair, in time order
  // Path lengths (sums of distances between consecutive positions) of the whole ground truth and
  // of its matched poses (the latter is what evo prints after synchronisation).
  double groundtruth_length = 0.0;
  double matched_groundtruth_length = 0.0;
  // The pairs' poses in time order: the estimate after alignment, and the ground truth. Plain
  // vectors, not Trajectory: evo's association may pair one pose of the longer list twice.
  std::vector<StampedPose> aligned_estimate;
  std::vector<StampedPose> matched_groundtruth;
};

// Throws InputError when fewer than 3 poses match (for every alignment, so that the three modes
// accept the same inputs), and, for se3 / sim3, when the matched positions are degenerate for
// Umeyama (all on one line or one point: the rotation about that line is undetermined), which
// evo rejects with the same rank test. The messages give the counts and time spans.
AteResult compute_ate(const Trajectory& estimate, const Trajectory& groundtruth, const AteOptions& options = {});

// Sum of |p_i+1 - p_i| over the trajectory's positions.
double path_length(const Trajectory& trajectory);

}  // namespace e2egs::host
