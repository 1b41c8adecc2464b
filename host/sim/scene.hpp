#pragma once
// A simulator scene: camera, sensor model, procedural room and a keyframed camera path, read from
// a TOML file (assets/scenes/*.toml; every key is documented in assets/scenes/README.md).

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace e2egs::host::sim {

enum class PrimitiveKind { Room, Box, Sphere };
enum class TextureKind { Constant, Step, Gradient, Checker, Stripes, Noise, Dots, Glyphs };
enum class LogMode { Plain, LinLog };

struct SceneObject {
  PrimitiveKind kind = PrimitiveKind::Box;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  // full extents (rooms, boxes)
  double radius = 0.5;                              // spheres
  double yaw_degrees = 0;                           // boxes: rotation about world y
  TextureKind texture = TextureKind::Constant;
  double texture_scale = 0.25;  // metres per texture unit
  double texture_angle_degrees = 0;
  double albedo = 0.5;
  double contrast = 0.5;  // pattern amplitude relative to albedo
  uint32_t seed = 0;
};

struct Keyframe {
  double t = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at = Eigen::Vector3d::UnitZ();
  double roll_degrees = 0;
};

struct SensorModel {
  double contrast_positive = 0.25;
  double contrast_negative = 0.25;
  double threshold_sigma = 0.0;  // per-pixel spread of both thresholds (clamped at 0.01)
  double refractory = 0.0;       // seconds
  double shot_noise_rate = 0.0;  // events per pixel per second
  double leak_rate = 0.0;        // reference drift, thresholds per second
  LogMode log = LogMode::Plain;
  double log_eps = 1e-3;
};

struct RenderSettings {
  uint32_t supersample = 3;
  double ambient = 0.45;
  Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.8, -0.5).normalized();
  double max_pixel_motion = 0.25;  // image motion between samples, pixels (adaptive steps)
  double min_step = 1e-5;          // seconds
  double max_step = 5e-3;
};

struct Scene {
  std::string name;
  double duration = 1.0;
  uint32_t seed = 1;
  uint32_t width = 160, height = 120;
  double fx = 140, fy = 140, cx = 79.5, cy = 59.5;  // OpenCV: integer coordinates are pixel centres
  SensorModel sensor;
  RenderSettings render;
  double frame_rate = 20;         // ground-truth frames per second
  double groundtruth_rate = 200;  // ground-truth poses per second
  std::vector<Keyframe> keyframes;
  std::vector<SceneObject> objects;
};

// Throws InputError naming the file, line and key for syntax errors, unknown keys, wrong types
// and out-of-range values. `overrides` are "key.path=value" pairs (TOML values) applied on top;
// path segments may index arrays of tables, e.g. "objects[0].texture".
Scene load_scene(const std::filesystem::path& path,
                 const std::vector<std::pair<std::string, std::string>>& overrides = {});
Scene parse_scene(std::string_view toml_text, const std::string& source_name,
                  const std::vector<std::pair<std::string, std::string>>& overrides = {});

}  // namespace e2egs::host::sim
