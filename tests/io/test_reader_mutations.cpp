// Every reader of a user's file, fed seeded mutations of a valid file (bytes replaced by digits,
// signs, separators and words such as nan or 1e308, runs deleted, the file cut short), either reads
// it or throws InputError naming the file: never another exception, whose message would name no
// file, and never a crash. A 1e308-sized quaternion once escaped read_tum this way.
#include "tests/temp_dir.hpp"
#include "host/camera/calibration_io.hpp"
#include "host/eval/frame_list.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/events/replica_npy.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/gaussian_ply.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/config.hpp"
#include "host/sim/scene.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace e2egs::testing {
namespace {

namespace fs = std::filesystem;

std::string mutate(std::string text, std::mt19937& rng, bool binary) {
  static constexpr std::array<const char*, 12> kWords = {"nan", "inf", "-inf", "1e308", "-1", "0", "99999999999",
                                                         "1.5.5", " ", "\n", "\n\n", "x"};
  static const std::string kBytes = "0123456789.-+e \t\n,:[]{}\"";
  const auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  const size_t edits = 1 + pick(8);
  for (size_t e = 0; e < edits && !text.empty(); ++e) {
    const size_t at = pick(text.size());
    switch (pick(4)) {
      case 0: text[at] = binary ? char(pick(256)) : kBytes[pick(kBytes.size())]; break;
      case 1: text.erase(at, 1 + pick(12)); break;
      case 2: text.insert(at, kWords[pick(kWords.size())]); break;
      default: if (pick(4) == 0) text.resize(at); break;  // cut short, now and then
    }
  }
  return text;
}

// Runs `read` on `rounds` mutations of `valid` written to `name`; fails on anything but success or
// an InputError whose message names the file.
void expect_only_input_errors(const std::string& name, const std::string& valid,
                              const std::function<void(const fs::path&)>& read, bool binary = false,
                              size_t rounds = 400) {
  TempDir dir;
  {
    const fs::path file = dir.write(name, valid);
    ASSERT_NO_THROW(read(file)) << name << ": the unmutated file must read";
  }
  std::mt19937 rng(2026);
  size_t refused = 0;
  for (size_t round = 0; round < rounds; ++round) {
    const std::string text = mutate(valid, rng, binary);
    const fs::path file = dir.write(name, text);
    try {
      read(file);
    } catch (const host::InputError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos)
          << name << ", round " << round << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << ", round " << round << ": not an InputError: " << e.what() << "\n--- input:\n" << text;
    }
  }
  EXPECT_GT(refused, rounds / 4) << name << ": the mutations should break the file most of the time";
}

host::EventStream small_stream() {
  host::EventStream events;
  events.sensor = {64, 48};
  for (uint32_t i = 0; i < 12; ++i)
    events.push_back(0.001 * i, uint16_t(5 * i % 64), uint16_t(3 * i % 48), int8_t(i % 2 ? 1 : -1));
  return events;
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ReaderMutations, TumTrajectory) {
  std::string text = "# timestamp tx ty tz qx qy qz qw\n";
  for (int i = 0; i < 8; ++i)
    text += fmt::format("{} {} 0.5 -1.25 0 0 {} {}\n", 0.1 * i, 0.01 * i, std::sin(0.05 * i), std::cos(0.05 * i));
  expect_only_input_errors("traj.txt", text, [](const fs::path& f) { host::read_tum(f); });
}

TEST(ReaderMutations, TumVieMocap) {
  const std::string text =
      "# timestamp[us] tx ty tz qx qy qz qw\n1000000 1 2 3 0 0 0 1\n1005000 1.1 2 3 0 0 0.70710678 0.70710678\n"
      "1010000 1.2 2 3 0 0 0.70710678 0.70710678\n";
  expect_only_input_errors("mocap_data.txt", text,
                           [](const fs::path& f) { host::read_tumvie_mocap(f, Eigen::Isometry3d::Identity()); });
}

TEST(ReaderMutations, EcdCalibrationAndEvents) {
  expect_only_input_errors("calib.txt", "199.092366542 198.82882047 132.192071378 110.712660011 -0.368436311798 "
                                        "0.150947243557 -0.000296130534385 -0.000759431726241 0.0\n",
                           [](const fs::path& f) { host::read_ecd_calibration(f, {240, 180}); });
  std::string events;
  for (int i = 0; i < 40; ++i)
    events += fmt::format("{:.6f} {} {} {}\n", 0.001 * i, (7 * i) % 240, (5 * i) % 180, i % 2);
  expect_only_input_errors("events.txt", events,
                           [](const fs::path& f) { host::read_ecd_events(f, host::SensorSize{240, 180}); });
}

TEST(ReaderMutations, FrameList) {
  std::string text;
  for (int i = 0; i < 5; ++i) text += fmt::format("{:.6f} frames/frame_{:06d}.png\n", 0.05 * i, i);
  expect_only_input_errors("images.txt", text, [](const fs::path& f) { host::read_frame_list(f); });
}

TEST(ReaderMutations, TumVieCalibrationJson) {
  const std::string text =
      "{\"value0\": {\"T_imu_cam\": [{\"px\": 0, \"py\": 0, \"pz\": 0, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}], "
      "\"intrinsics\": [{\"camera_type\": \"kb4\", \"intrinsics\": {\"fx\": 100, \"fy\": 101, \"cx\": 80, \"cy\": 60, "
      "\"k1\": 0.01, \"k2\": -0.02, \"k3\": 0.003, \"k4\": -0.0004}}], \"resolution\": [[160, 120]]}}\n";
  expect_only_input_errors("calibration.json", text, [](const fs::path& f) { host::read_tum_vie_calibration(f, 0); });
}

TEST(ReaderMutations, GaussianPly) {
  TempDir dir;
  std::vector<shared::GaussianParams> gaussians(6);
  for (size_t i = 0; i < gaussians.size(); ++i) {
    gaussians[i].mean_x = 0.1f * float(i);
    gaussians[i].rot_w = 1.0f;
    gaussians[i].f_dc = 0.5f;
  }
  const fs::path valid = dir / "valid.ply";
  host::write_gaussian_ply(valid, gaussians);
  expect_only_input_errors(
      "gaussians.ply", file_bytes(valid), [](const fs::path& f) { host::read_gaussian_ply(f); }, true);
}

TEST(ReaderMutations, ReplicaPoseMatrices) {
  TempDir dir;
  std::string matrices, times;
  for (int i = 0; i < 5; ++i) {
    const double c = std::cos(0.1 * i), s = std::sin(0.1 * i);
    matrices += fmt::format("{} {} 0 {} {} {} 0 0.5 0 0 1 -1 0 0 0 1\n", c, -s, 0.1 * i, s, c);
    times += fmt::format("{}\n", 0.05 * i);
  }
  const fs::path poses_ts = dir.write("poses_ts.txt", times);
  expect_only_input_errors("traj.txt", matrices, [&](const fs::path& f) { host::read_pose_matrices(f, poses_ts); });
  const fs::path traj = dir.write("traj.txt", matrices);
  expect_only_input_errors("poses_ts.txt", times, [&](const fs::path& f) { host::read_pose_matrices(traj, f); });
}

TEST(ReaderMutations, TumVieHdf5) {
  TempDir dir;
  const fs::path valid = dir / "valid.h5";
  host::write_tumvie_events(valid, small_stream());
  expect_only_input_errors("events_left.h5", file_bytes(valid),
                           [](const fs::path& f) { host::read_tumvie_events(f, host::SensorSize{64, 48}); }, true);
}

TEST(ReaderMutations, ReplicaNpy) {
  TempDir dir;
  const host::EventStream events = small_stream();
  const fs::path valid = dir / "valid.npy";
  host::write_replica_events(valid, events);
  host::ReplicaReadOptions options;
  options.sensor = host::SensorSize{64, 48};
  expect_only_input_errors(
      "events.npy", file_bytes(valid), [&](const fs::path& f) { host::read_replica_events(f, options); }, true);
}

TEST(ReaderMutations, ConfigAndSceneToml) {
  TempDir dir;
  const fs::path config = dir / "config.toml";
  host::pipeline::write_config(config, host::pipeline::Config{});
  expect_only_input_errors("run.toml", file_bytes(config), [](const fs::path& f) { host::pipeline::load_config(f); });
  expect_only_input_errors("scene.toml", file_bytes(std::string(E2EGS_SOURCE_DIR) + "/assets/scenes/tiny_room.toml"),
                           [](const fs::path& f) { host::sim::load_scene(f); });
}

}  // namespace
}  // namespace e2egs::testing
