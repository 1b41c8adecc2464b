#include "host/camera/calibration_io.hpp"
#include "host/io/input_error.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

namespace e2egs::testing {
namespace {

using host::InputError;


// The values of ECD's shapes_rotation calib.txt.
constexpr const char* kEcdLine =
    "199.092366542 198.82882047 132.192071378 110.712660011 -0.368436311798 0.150947243557 "
    "-0.000296130534385 -0.000759431726241 0.0\n";

TEST(EcdCalibration, ReadsTheNineNumbers) {
  TempDir dir;
  const host::CameraModel camera =
      host::read_ecd_calibration(dir.write("calib.txt", std::string("# fx fy cx cy k1 k2 p1 p2 k3\n") + kEcdLine),
                                 host::SensorSize{240, 180});
  EXPECT_EQ(camera.model(), host::DistortionModel::RadTan);
  EXPECT_EQ(camera.intrinsics().fx, 199.092366542);
  EXPECT_EQ(camera.intrinsics().fy, 198.82882047);
  EXPECT_EQ(camera.intrinsics().cx, 132.192071378);
  EXPECT_EQ(camera.intrinsics().cy, 110.712660011);
  EXPECT_EQ(camera.intrinsics().width, 240u);
  EXPECT_EQ(camera.intrinsics().height, 180u);
  const std::vector<double> k(camera.coefficients().begin(), camera.coefficients().end());
  EXPECT_EQ(k, (std::vector<double>{-0.368436311798, 0.150947243557, -0.000296130534385, -0.000759431726241, 0.0}));
}

TEST(EcdCalibration, ErrorsNameFileAndLine) {
  auto check = [](const std::string& contents, std::initializer_list<std::string> parts) {
    TempDir dir;
    const auto file = dir.write("calib.txt", contents);
    expect_error([&] { host::read_ecd_calibration(file, {240, 180}); }, parts);
  };
  check("199 199 132 110 -0.3 0.1 0 0\n", {"calib.txt:1:", "expected 9 numbers", "found 8"});
  check("# header\n\n199 199 132 110 -0.3 0.1 0 0 0 0\n", {"calib.txt:3:", "found 10"});
  check("199 199 132 110 -0.3 x 0 0 0\n", {"calib.txt:1:", "k2 'x'"});
  check("199 199 nan 110 -0.3 0.1 0 0 0\n", {"calib.txt:1:", "cx 'nan'"});
  check("-199 199 132 110 -0.3 0.1 0 0 0\n", {"calib.txt:1:", "focal"});
  check(std::string(kEcdLine) + "# note\n" + kEcdLine, {"calib.txt:3:", "second calibration line"});
  check("# only a comment\n", {"calib.txt", "no calibration line"});
  TempDir dir;
  expect_error([&] { host::read_ecd_calibration(dir / "calib.txt", {240, 180}); }, {"calib.txt"});
  expect_error([&] { host::read_ecd_calibration(dir.write("c.txt", kEcdLine), {0, 180}); }, {"c.txt:1:", "size"});
}

// A TUM-VIE-style calibration of four cameras; camera i has fx = 1000 + i and so on, so that a
// wrong index shows. Keys named in `omit` are left out of camera 2's entries.
std::string tumvie_json(const std::set<std::string>& omit = {}, const std::string& type2 = "kb4") {
  auto key = [&](const std::string& name, const std::string& value, size_t i) {
    return (i == 2 && omit.count(name)) ? std::string() : fmt::format("\"{}\": {}, ", name, value);
  };
  std::string intrinsics, resolution, extrinsics;
  for (size_t i = 0; i < 4; ++i) {
    const std::string sep = i ? ", " : "";
    std::string k = key("fx", fmt::format("{}", 1000 + i), i) + key("fy", fmt::format("{}", 1010 + i), i) +
                    key("cx", fmt::format("{}", 640 + i), i) + key("cy", fmt::format("{}", 360 + i), i) +
                    key("k1", "-0.02", i) + key("k2", "0.03", i) + key("k3", "-0.01", i) + key("k4", "0.002", i);
    if (!k.empty()) k.resize(k.size() - 2);  // the trailing ", "
    intrinsics += sep + fmt::format("{{\"camera_type\": \"{}\", \"intrinsics\": {{{}}}}}", i == 2 ? type2 : "kb4", k);
    resolution += sep + (i == 2 && omit.count("resolution") ? "[1280]" : (i < 2 ? "[1024, 1024]" : "[1280, 720]"));
    std::string pose = key("px", fmt::format("{}", 0.01 * i), i) + key("py", "0.02", i) + key("pz", "-0.03", i) +
                       key("qx", "0.0", i) + key("qy", "0.0", i) + key("qz", i == 2 ? "0.70710678" : "0.0", i) +
                       key("qw", i == 2 ? "0.70710678" : "1.0", i);
    if (!pose.empty()) pose.resize(pose.size() - 2);
    extrinsics += sep + "{" + pose + "}";
  }
  return fmt::format(
      "{{\n  \"value0\": {{\n    \"T_imu_cam\": [{}],\n    \"intrinsics\": [{}],\n    \"resolution\": [{}],\n"
      "    \"calib_accel_bias\": [0, 0, 0]\n  }}\n}}\n",
      extrinsics, intrinsics, resolution);
}

TEST(TumVieCalibration, ReadsTheChosenEventCamera) {
  TempDir dir;
  const auto file = dir.write("calibration.json", tumvie_json());
  const host::TumVieCamera left = host::read_tum_vie_calibration(file, 2);
  EXPECT_EQ(left.camera.model(), host::DistortionModel::Equidistant);
  EXPECT_EQ(left.camera.intrinsics().fx, 1002.0);
  EXPECT_EQ(left.camera.intrinsics().fy, 1012.0);
  EXPECT_EQ(left.camera.intrinsics().cx, 642.0);
  EXPECT_EQ(left.camera.intrinsics().cy, 362.0);
  EXPECT_EQ(left.camera.intrinsics().width, 1280u);
  EXPECT_EQ(left.camera.intrinsics().height, 720u);
  const std::vector<double> k(left.camera.coefficients().begin(), left.camera.coefficients().end());
  EXPECT_EQ(k, (std::vector<double>{-0.02, 0.03, -0.01, 0.002}));
  EXPECT_LT((left.T_imu_camera.translation() - Eigen::Vector3d(0.02, 0.02, -0.03)).norm(), 1e-15);
  // A quarter turn about z: the camera's x axis is the IMU's y axis.
  EXPECT_LT((left.T_imu_camera.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-8);

  const host::TumVieCamera right = host::read_tum_vie_calibration(file, 3);
  EXPECT_EQ(right.camera.intrinsics().fx, 1003.0);
  EXPECT_EQ(host::read_tum_vie_calibration(file, 0).camera.intrinsics().width, 1024u);
}

TEST(TumVieCalibration, ErrorsNameTheKeyPath) {
  auto check = [](const std::string& json, size_t index, std::initializer_list<std::string> parts) {
    TempDir dir;
    const auto file = dir.write("calibration.json", json);
    expect_error([&] { host::read_tum_vie_calibration(file, index); }, parts);
  };
  check(tumvie_json({"k3"}), 2, {"calibration.json", "missing key 'value0.intrinsics[2].intrinsics.k3'"});
  check(tumvie_json({"fx"}), 2, {"'value0.intrinsics[2].intrinsics.fx'"});
  check(tumvie_json({"qw"}), 2, {"'value0.T_imu_cam[2].qw'"});
  check(tumvie_json({"resolution"}), 2, {"'value0.resolution[2][1]'"});
  check(tumvie_json(), 4, {"'value0.intrinsics[4]'", "has 4 entries"});
  check(tumvie_json({}, "ds"), 2, {"value0.intrinsics[2].camera_type", "'ds'"});
  check("{\"value0\": {}}", 2, {"missing key 'value0.intrinsics'"});
  check("{\"value1\": {}}", 2, {"missing key 'value0'"});
  check("{\"value0\": {\"intrinsics\": 5}}", 2, {"'value0.intrinsics' is not an array"});
  check("{\"value0\": ", 2, {"calibration.json", "not valid JSON"});
  std::string text = tumvie_json();
  text.replace(text.find("\"fx\": 1002"), 10, "\"fx\": \"1002\"");
  check(text, 2, {"'value0.intrinsics[2].intrinsics.fx' is not a number"});
  text = tumvie_json();
  text.replace(text.find("\"fx\": 1002"), 10, "\"fx\": -1002");
  check(text, 2, {"'value0.intrinsics[2].intrinsics'", "focal"});
  text = tumvie_json();
  text.replace(text.find("[1280, 720], [1280"), 11, "[1280, 0]");
  check(text, 2, {"'value0.resolution[2][1]' is not an integer"});
  text = tumvie_json();
  text.replace(text.find("\"qz\": 0.70710678, \"qw\": 0.70710678"), 34, "\"qz\": 0, \"qw\": 0");
  check(text, 2, {"'value0.T_imu_cam[2]' has a zero-norm quaternion"});
}

}  // namespace
}  // namespace e2egs::testing
