#include "host/io/input_error.hpp"
#include "host/sim/camera_path.hpp"
#include "host/sim/scene.hpp"

#include <gtest/gtest.h>

namespace e2egs::testing {
namespace {

using host::sim::parse_scene;

const char* kMinimal = R"(
name = "minimal"
duration = 1.0
keyframes = [
  { t = 0.0, position = [0, 0, 0], look_at = [0, 0, 1] },
  { t = 1.0, position = [1, 0, 0], look_at = [1, 0, 1] },
]
[[objects]]
kind = "room"
size = [4, 3, 4]
)";

void expect_error(const std::string& text, const std::string& part,
                  const std::vector<std::pair<std::string, std::string>>& overrides = {}) {
  try {
    parse_scene(text, "scene.toml", overrides);
    ADD_FAILURE() << "no error; expected '" << part << "'";
  } catch (const host::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Scene, DefaultsAndValues) {
  const auto s = parse_scene(kMinimal, "scene.toml");
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.keyframes.size(), 2u);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].kind, host::sim::PrimitiveKind::Room);
  EXPECT_DOUBLE_EQ(s.objects[0].size.y(), 3.0);
  EXPECT_DOUBLE_EQ(s.cx, (s.width - 1) / 2.0);  // OpenCV: pixel centres at integers
}

TEST(Scene, OverridesApplyTomlValues) {
  const auto s = parse_scene(kMinimal, "scene.toml", {{"sensor.shot_noise_rate", "5"}, {"duration", "0.5"}});
  EXPECT_DOUBLE_EQ(s.sensor.shot_noise_rate, 5.0);
  EXPECT_DOUBLE_EQ(s.duration, 0.5);
  expect_error(kMinimal, "not a TOML value", {{"duration", "[1,"}});
  const auto t = parse_scene(kMinimal, "scene.toml", {{"objects[0].texture", "\"dots\""}});
  EXPECT_EQ(t.objects[0].texture, host::sim::TextureKind::Dots);
  expect_error(kMinimal, "no table objects[3]", {{"objects[3].texture", "\"dots\""}});
  // A bad value a --set gave is named by the argument, not by a line of the file.
  expect_error(kMinimal, "--set duration=0: 'duration' must be positive, got 0", {{"duration", "0"}});
  expect_error(kMinimal, "--set sensor.refractory=2: 'sensor.refractory' must lie in [0, 1], got 2",
               {{"sensor.refractory", "2"}});
  expect_error(kMinimal, "--set objects[0].albedo=-1: 'objects[0].albedo' must lie in [0, 1], got -1",
               {{"objects[0].albedo", "-1"}});
  expect_error(kMinimal, "--set camera.colour=1: 'camera.colour' is not a known scene key", {{"camera.colour", "1"}});
  expect_error(kMinimal, "--set duration=5: 'keyframes' must span [0, duration = 5] s", {{"duration", "5"}});
  // Rates that would fill the disk with frames or the memory with poses.
  expect_error(kMinimal, "--set frame_rate=1e9: 'frame_rate' must be at most 1000, got 1000000000", {{"frame_rate", "1e9"}});
  expect_error(kMinimal, "'groundtruth_rate' must be at most 100000, got 4294967296", {{"groundtruth_rate", "4294967296"}});
}

TEST(Scene, ErrorsNameFileLineAndKey) {
  expect_error("colour = 3\n" + std::string(kMinimal), "scene.toml:1: 'colour' is not a known scene key");
  expect_error(std::string(kMinimal) + "colour = 3\n", "scene.toml:11: 'objects[0].colour' is not a known scene key");
  expect_error(std::string(kMinimal) + "[camera]\nfx = -1\n", "'camera.fx' must be positive");
  expect_error(std::string(kMinimal) + "[camera]\nwidth = 1.5\n", "'camera.width' must be an integer");
  expect_error(std::string(kMinimal) + "[sensor]\nlog = \"ln\"\n", "must be one of log, linlog");
  expect_error(std::string(kMinimal) + "[[objects]]\nkind = \"cone\"\n", "'objects[1].kind' must be one of");
  expect_error(std::string(kMinimal) + "[[objects]]\nsize = [1, 2]\n", "'objects[1].size' must be an array of 3");
  expect_error("duration = 2.0\n" + std::string(kMinimal).substr(std::string(kMinimal).find("keyframes")),
               "must span [0, duration");
  expect_error("name = \"x\"\nduration = = 1\n", "scene.toml:2:");
}

TEST(CameraPath, InterpolatesKeyframesSmoothly) {
  const auto s = parse_scene(kMinimal, "scene.toml");
  const host::sim::CameraPath path(s.keyframes);
  EXPECT_TRUE(path.pose_at(0).translation().isApprox(Eigen::Vector3d(0, 0, 0), 1e-12));
  EXPECT_TRUE(path.pose_at(1).translation().isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  // Two keyframes: the Hermite tangents equal the chord, so motion is uniform.
  EXPECT_TRUE(path.pose_at(0.25).translation().isApprox(Eigen::Vector3d(0.25, 0, 0), 1e-12));
  const Eigen::Matrix3d r = path.pose_at(0.5).linear();
  EXPECT_TRUE(r.col(2).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));    // forward
  EXPECT_TRUE(r.col(1).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));   // image y is world down
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(path.pose_at(-1).isApprox(path.pose_at(0)));  // clamped
}

TEST(CameraPath, RejectsLookingStraightUp) {
  std::vector<host::sim::Keyframe> keys(2);
  keys[0].look_at = Eigen::Vector3d(0, 5, 0);
  keys[1].t = 1;
  EXPECT_THROW(host::sim::CameraPath path(keys), host::InputError);
}

}  // namespace
}  // namespace e2egs::testing
