#pragma once
// Camera trajectories: time-stamped camera-to-world poses (OpenCV camera axes: x right, y down,
// z forward), continuous-time lookup by geodesic interpolation, the file formats the datasets
// and evo use, and evo's timestamp association.

#include <Eigen/Geometry>

#include <cstddef>
#include <filesystem>
#include <span>
#include <utility>
#include <vector>

namespace e2egs::host {

struct StampedPose {
  double t = 0.0;  // seconds
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
};

// What pose_at does for a time outside [start_time(), end_time()].
enum class OutOfRange {
  Throw,        // std::out_of_range naming the time and the span
  Clamp,        // the first or last pose
  Extrapolate,  // continue the first or last segment at its constant twist (a single pose: clamp)
};

class Trajectory {
 public:
  Trajectory() = default;
  // Times must be finite and strictly increasing (std::invalid_argument otherwise; the readers
  // check first and name the file and line).
  explicit Trajectory(std::vector<StampedPose> poses);

  // Appends a pose later than the last one (std::invalid_argument otherwise).
  void push_back(const StampedPose& pose);

  size_t size() const noexcept { return poses_.size(); }
  bool empty() const noexcept { return poses_.empty(); }
  const StampedPose& operator[](size_t i) const { return poses_[i]; }
  const std::vector<StampedPose>& poses() const noexcept { return poses_; }
  std::vector<double> times() const;
  double start_time() const;  // std::out_of_range when empty
  double end_time() const;

  // T_world_camera at time t: interpolate(T_i, T_i+1, (t - t_i) / (t_i+1 - t_i)) between the
  // bracketing poses (see se3.hpp), the stored pose itself at a stored time. Throws
  // std::out_of_range for an empty trajectory, and outside the span unless told otherwise.
  Eigen::Isometry3d pose_at(double t, OutOfRange outside = OutOfRange::Throw) const;

 private:
  std::vector<StampedPose> poses_;
};

// TUM RGB-D format, one pose a line: "t tx ty tz qx qy qz qw" (seconds; quaternion w last;
// camera-to-world). '#' lines and blank lines are skipped; quaternions are normalised. Throws
// InputError naming file:line for a wrong field count, a non-numeric or non-finite field, a
// zero-norm quaternion or a time not later than the previous line's.
Trajectory read_tum(const std::filesystem::path& path);
// The same layout with times in another unit (TUM-VIE mocap files count microseconds: 1e-6).
Trajectory read_tum(const std::filesystem::path& path, double seconds_per_unit);
// TUM-VIE motion-capture ground truth ("t[us] tx ty tz qx qy qz qw" of the IMU/marker body in the
// mocap world) turned into camera-to-world poses with the calibration's T_imu_cam:
// T_world_camera = T_world_imu * T_imu_camera.
Trajectory read_tumvie_mocap(const std::filesystem::path& path, const Eigen::Isometry3d& T_imu_camera);

// Writes a "# t tx ty tz qx qy qz qw" header then one line a pose: time with %.9f (1 ns), the
// other fields with %.9g (9 significant digits; quaternion with w >= 0). Atomic: the file
// appears complete or not at all.
void write_tum(const std::filesystem::path& path, const Trajectory& trajectory);

// IncEventGS Replica layout: traj_txt holds one row-major 4x4 camera-to-world matrix a line (16
// numbers), poses_ts_txt one time a line; the counts must agree and times strictly increase.
// The bottom row must be 0 0 0 1 and the rotation orthonormal with det +1, each within 1e-4
// (the files carry ~6-8 printed digits); the rotation is then replaced by its nearest exact
// rotation. Errors name the file and line.
Trajectory read_pose_matrices(const std::filesystem::path& traj_txt, const std::filesystem::path& poses_ts_txt);

// Timestamp association as evo's sync.associate_trajectories / matching_time_indices do it:
// the shorter list (b when the lengths are equal) is walked in order; each of its stamps is
// paired with the nearest stamp of the longer list (the earliest one on ties, as numpy.argmin),
// and the pair is kept when |difference| <= max_dt. A stamp of the longer list may therefore be
// paired more than once. Returns (index into a, index into b) pairs, ordered by the shorter
// list's index. Both lists must be sorted non-decreasing (std::invalid_argument otherwise).
std::vector<std::pair<size_t, size_t>> associate(std::span<const double> a_times, std::span<const double> b_times,
                                                 double max_dt = 0.01);

}  // namespace e2egs::host
