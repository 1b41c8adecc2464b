// Trajectory files: TUM text (read and write) and the IncEventGS Replica matrices (read).

#include "host/geometry/numeric_text.hpp"
#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace e2egs::host {
namespace {

// Tolerance for the matrices of read_pose_matrices: text files carry 6-8 digits, so exact
// orthonormality is not to be had, but anything worse than this is a wrong file, not rounding.
constexpr double kMatrixTolerance = 1e-4;

void check_later(const std::filesystem::path& file, size_t line, double t, const std::vector<StampedPose>& poses) {
  if (!poses.empty() && !(t > poses.back().t))
    throw_at_line(file, line,
                  fmt::format("time {:.9f} is not later than the previous line's {:.9f}", t, poses.back().t));
}

}  // namespace

Trajectory read_tum(const std::filesystem::path& path) { return read_tum(path, 1.0); }

Trajectory read_tumvie_mocap(const std::filesystem::path& path, const Eigen::Isometry3d& T_imu_camera) {
  Trajectory imu = read_tum(path, 1e-6);
  std::vector<StampedPose> cameras;
  cameras.reserve(imu.size());
  for (const StampedPose& p : imu.poses()) cameras.push_back({p.t, p.T_world_camera * T_imu_camera});
  return Trajectory(std::move(cameras));
}

Trajectory read_tum(const std::filesystem::path& path, double seconds_per_unit) {
  const MappedFile file(path);
  static constexpr const char* kNames[8] = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  std::vector<StampedPose> poses;
  for (const DataLine& line : split_data_lines(file.text())) {
    if (line.fields.size() != 8)
      throw_at_line(path, line.number,
                    fmt::format("expected 8 fields 't tx ty tz qx qy qz qw', found {}", line.fields.size()));
    double v[8];
    for (size_t i = 0; i < 8; ++i) v[i] = parse_finite(path, line.number, kNames[i], line.fields[i]);
    v[0] *= seconds_per_unit;
    check_later(path, line.number, v[0], poses);
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen's constructor takes w first
    if (!(q.norm() > 1e-12)) throw_at_line(path, line.number, "quaternion (qx qy qz qw) has zero norm");
    poses.push_back({v[0], make_pose(rotation_from_quaternion(q), Eigen::Vector3d(v[1], v[2], v[3]))});
  }
  return Trajectory(std::move(poses));
}

void write_tum(const std::filesystem::path& path, const Trajectory& trajectory) {
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "w");
    if (!f) throw_in_file(path, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fprintf(f, "# t tx ty tz qx qy qz qw\n");
    for (const StampedPose& pose : trajectory.poses()) {
      const Eigen::Vector3d t = pose.T_world_camera.translation();
      const Eigen::Quaterniond q = quaternion_from_rotation(pose.T_world_camera.linear());
      std::fprintf(f, "%.9f %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", pose.t, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
                   q.w());
    }
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) throw_in_file(path, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

Trajectory read_pose_matrices(const std::filesystem::path& traj_txt, const std::filesystem::path& poses_ts_txt) {
  const MappedFile times_file(poses_ts_txt);
  const std::vector<DataLine> time_lines = split_data_lines(times_file.text());
  const MappedFile matrix_file(traj_txt);
  const std::vector<DataLine> matrix_lines = split_data_lines(matrix_file.text());
  if (time_lines.size() != matrix_lines.size())
    throw_in_file(traj_txt, fmt::format("holds {} poses but {} holds {} times", matrix_lines.size(),
                                        poses_ts_txt.string(), time_lines.size()));

  std::vector<StampedPose> poses;
  poses.reserve(matrix_lines.size());
  for (size_t k = 0; k < matrix_lines.size(); ++k) {
    const DataLine& time_line = time_lines[k];
    if (time_line.fields.size() != 1)
      throw_at_line(poses_ts_txt, time_line.number, fmt::format("expected 1 time, found {} fields", time_line.fields.size()));
    const double t = parse_finite(poses_ts_txt, time_line.number, "time", time_line.fields[0]);
    check_later(poses_ts_txt, time_line.number, t, poses);

    const DataLine& line = matrix_lines[k];
    if (line.fields.size() != 16)
      throw_at_line(traj_txt, line.number,
                    fmt::format("expected 16 numbers (a row-major 4x4 matrix), found {}", line.fields.size()));
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i)
      M(i / 4, i % 4) = parse_finite(traj_txt, line.number, fmt::format("entry ({},{})", i / 4, i % 4),
                                     line.fields[static_cast<size_t>(i)]);
    if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > kMatrixTolerance)
      throw_at_line(traj_txt, line.number,
                    fmt::format("bottom row is ({} {} {} {}), not (0 0 0 1)", M(3, 0), M(3, 1), M(3, 2), M(3, 3)));
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > kMatrixTolerance)
      throw_at_line(traj_txt, line.number,
                    fmt::format("rotation is not orthonormal: max |R^T R - I| = {:.3g} (tolerance {})", error,
                                kMatrixTolerance));
    if (R.determinant() < 0.0)
      throw_at_line(traj_txt, line.number, "rotation has determinant -1 (a reflection, not a rotation)");
    poses.push_back({t, make_pose(nearest_rotation(R), M.topRightCorner<3, 1>())});
  }
  return Trajectory(std::move(poses));
}

}  // namespace e2egs::host
