#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/input_error.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

namespace e2egs::testing {
namespace {

using host::InputError;


void expect_tum_error(const std::string& contents, std::initializer_list<std::string> parts) {
  TempDir dir;
  const auto file = dir.write("traj.tum", contents);
  expect_error([&] { host::read_tum(file); }, parts);
}

host::Trajectory random_trajectory(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), dt(0.001, 0.2);
  host::Trajectory trajectory;
  double t = 0.0123456789;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d w = 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng)) / std::sqrt(3.0);
    trajectory.push_back({t, host::make_pose(host::so3_exp(w), Eigen::Vector3d(u(rng), u(rng), u(rng)))});
    t += dt(rng);
  }
  return trajectory;
}

TEST(TumTrajectory, WriteThenReadRoundTripsTo1e9) {
  TempDir dir;
  const host::Trajectory written = random_trajectory(200, 10);
  host::write_tum(dir / "out.txt", written);
  const host::Trajectory read = host::read_tum(dir / "out.txt");
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_NEAR(read[i].t, written[i].t, 1e-9);  // %.9f: half a nanosecond
    // %.9g on values in (-1, 1): 9 decimals, so within 5e-10.
    const Eigen::Vector3d dt = read[i].T_world_camera.translation() - written[i].T_world_camera.translation();
    EXPECT_LT(dt.cwiseAbs().maxCoeff(), 1e-9);
    // Each quaternion component rounded by <= 5e-10: rotation error (angle) <= ~2e-9.
    const Eigen::Matrix3d dR = read[i].T_world_camera.linear().transpose() * written[i].T_world_camera.linear();
    EXPECT_LT(host::so3_log(dR).norm(), 2e-9);
  }
  // The format itself: a header, then 8 fields with the time to 9 decimals.
  std::ifstream in(dir / "out.txt");
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header, "# t tx ty tz qx qy qz qw");
  EXPECT_EQ(first.substr(0, 12), "0.012345679 ");
  std::istringstream fields(first);
  int count = 0;
  for (std::string f; fields >> f;) ++count;
  EXPECT_EQ(count, 8);
}

TEST(TumTrajectory, ReadsCommentsBlankLinesAndUnnormalisedQuaternions) {
  TempDir dir;
  const auto file = dir.write("gt.txt",
                              "# timestamp tx ty tz qx qy qz qw\n"
                              "\n"
                              "1.0 1 2 3 0 0 0 2\r\n"               // identity, quaternion of norm 2
                              "1.5\t0 0 0 0 0 0.7071068 0.7071068\n"  // quarter turn about z
                              "   # an indented comment\n"
                              "2.0 0 0 0 1 0 0 0\n"                 // half turn about x
                              "2.5 0 0 0 1e308 1e308 0 0");          // its norm overflows; no newline
  const host::Trajectory t = host::read_tum(file);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0].t, 1.0);
  EXPECT_LT((t[0].T_world_camera.matrix() - host::make_pose(Eigen::Matrix3d::Identity(), {1, 2, 3}).matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-15);
  EXPECT_LT((t[1].T_world_camera.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-7);
  EXPECT_LT((t[2].T_world_camera.linear() * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_LT((t[3].T_world_camera.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(TumTrajectory, ErrorsNameFileAndLine) {
  expect_tum_error("# header\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n", {"traj.tum:3:", "expected 8 fields", "found 7"});
  expect_tum_error("1.0 0 0 0 0 0 0 1 5\n", {"traj.tum:1:", "found 9"});
  expect_tum_error("1.0 0 0 nan 0 0 0 1\n", {"traj.tum:1:", "tz 'nan' is not a finite number"});
  expect_tum_error("1.0 0 0 0 0 0 0 inf\n", {"traj.tum:1:", "qw 'inf'"});
  expect_tum_error("\n\n1.0 0 0 0 0 0 0 1x\n", {"traj.tum:3:", "qw '1x'"});
  expect_tum_error("abc 0 0 0 0 0 0 1\n", {"traj.tum:1:", "t 'abc'"});
  expect_tum_error("1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 0\n", {"traj.tum:2:", "zero norm"});
  expect_tum_error("1.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", {"traj.tum:2:", "not later than the previous"});
  expect_tum_error("1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n", {"traj.tum:2:", "not later"});
  TempDir dir;
  expect_error([&] { host::read_tum(dir / "missing.txt"); }, {"missing.txt"});
}

TEST(TumTrajectory, WriteIsAtomicAndRefusesMissingFolders) {
  TempDir dir;
  host::write_tum(dir / "a.txt", random_trajectory(3, 11));
  size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left beside it
  expect_error([&] { host::write_tum(dir / "nope/a.txt", random_trajectory(3, 11)); }, {"nope", "does not exist"});
  host::write_tum(dir / "empty.txt", host::Trajectory());
  EXPECT_TRUE(host::read_tum(dir / "empty.txt").empty());
}

// One IncEventGS-style line: the row-major 4x4 matrix at `digits` significant digits.
std::string matrix_line(const Eigen::Matrix4d& M, int digits = 17) {
  std::string line;
  for (int i = 0; i < 16; ++i) line += fmt::format("{}{:.{}g}", i ? " " : "", M(i / 4, i % 4), digits);
  return line + "\n";
}

TEST(PoseMatrices, ReadsTheReplicaLayout) {
  TempDir dir;
  const host::Trajectory truth = random_trajectory(20, 12);
  std::string traj, times;
  for (const auto& pose : truth.poses()) {
    traj += matrix_line(pose.T_world_camera.matrix(), 8);  // 8 digits, as such files are printed
    times += fmt::format("{:.17g}\n", pose.t);
  }
  const host::Trajectory read =
      host::read_pose_matrices(dir.write("traj.txt", traj), dir.write("poses_ts.txt", times));
  ASSERT_EQ(read.size(), truth.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].t, truth[i].t);
    const Eigen::Matrix3d R = read[i].T_world_camera.linear();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);  // repaired
    EXPECT_LT((read[i].T_world_camera.matrix() - truth[i].T_world_camera.matrix()).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(PoseMatrices, ErrorsNameFileAndLine) {
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  auto check = [](const std::string& traj, const std::string& times, std::initializer_list<std::string> parts) {
    TempDir dir;
    const auto traj_txt = dir.write("traj.txt", traj);
    const auto ts_txt = dir.write("poses_ts.txt", times);
    expect_error([&] { host::read_pose_matrices(traj_txt, ts_txt); }, parts);
  };
  const std::string two = matrix_line(I) + matrix_line(I);
  check(two, "0.0\n", {"traj.txt", "holds 2 poses", "poses_ts.txt holds 1 times"});
  check(matrix_line(I) + "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n", "0.0\n0.1\n", {"traj.txt:2:", "expected 16", "found 15"});
  Eigen::Matrix4d scaled = I;
  scaled(1, 1) = 1.001;
  check(matrix_line(I) + matrix_line(scaled), "0\n1\n", {"traj.txt:2:", "not orthonormal"});
  Eigen::Matrix4d reflection = I;
  reflection(2, 2) = -1.0;
  check(matrix_line(reflection), "0\n", {"traj.txt:1:", "reflection"});
  Eigen::Matrix4d bottom = I;
  bottom(3, 0) = 0.5;
  check(matrix_line(bottom), "0\n", {"traj.txt:1:", "bottom row"});
  check("1 0 0 0 0 1 0 0 0 0 1 nan 0 0 0 1\n", "0\n", {"traj.txt:1:", "entry (2,3) 'nan'"});
  check(two, "# times\n0.5\n0.5\n", {"poses_ts.txt:3:", "not later"});
  check(two, "0.5\n0.6 0.7\n", {"poses_ts.txt:2:", "expected 1 time, found 2"});
  // Small rounding passes: 1e-5 off orthonormal is within the 1e-4 tolerance.
  TempDir dir;
  Eigen::Matrix4d rounded = I;
  rounded(0, 1) = 1e-5;
  EXPECT_EQ(host::read_pose_matrices(dir.write("t.txt", matrix_line(rounded)), dir.write("s.txt", "0\n")).size(), 1u);
}

}  // namespace
}  // namespace e2egs::testing

namespace e2egs::testing {
namespace {

TEST(TumVieMocap, MicrosecondsAndTheImuToCameraTransform) {
  TempDir dir;
  const auto file = dir.write("mocap_data.txt",
                              "# timestamp[us] tx ty tz qx qy qz qw\n"
                              "1000000 1 2 3 0 0 0 1\n"
                              "1005000 1.1 2 3 0 0 0.7071067811865476 0.7071067811865476\n");
  Eigen::Isometry3d T_imu_cam = Eigen::Isometry3d::Identity();
  T_imu_cam.translation() = Eigen::Vector3d(0.1, 0, 0);
  const host::Trajectory t = host::read_tumvie_mocap(file, T_imu_cam);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].t, 1.0);
  EXPECT_NEAR(t[1].t, 1.005, 1e-12);
  EXPECT_TRUE(t[0].T_world_camera.translation().isApprox(Eigen::Vector3d(1.1, 2, 3), 1e-12));
  // 90 degrees about z: the camera's offset along the IMU's x points along world y.
  EXPECT_TRUE(t[1].T_world_camera.translation().isApprox(Eigen::Vector3d(1.1, 2.1, 3), 1e-9));
  const auto bad = dir.write("bad.txt", "1000000 1 2 3 0 0 0 1\n999999 1 2 3 0 0 0 1\n");
  EXPECT_THROW(host::read_tumvie_mocap(bad, T_imu_cam), host::InputError);
}

}  // namespace
}  // namespace e2egs::testing
