#include "host/camera/calibration_io.hpp"

#include "host/geometry/numeric_text.hpp"
#include "host/geometry/se3.hpp"
#include "host/io/input_error.hpp"
#include "host/io/json_node.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace e2egs::host {

CameraModel read_ecd_calibration(const std::filesystem::path& calib_txt, SensorSize sensor) {
  const MappedFile file(calib_txt);
  const std::vector<DataLine> lines = split_data_lines(file.text());
  if (lines.empty()) throw_in_file(calib_txt, "holds no calibration line 'fx fy cx cy k1 k2 p1 p2 k3'");
  if (lines.size() > 1)
    throw_at_line(calib_txt, lines[1].number, "a second calibration line; expected one 'fx fy cx cy k1 k2 p1 p2 k3'");
  const DataLine& line = lines.front();
  if (line.fields.size() != 9)
    throw_at_line(calib_txt, line.number,
                  fmt::format("expected 9 numbers 'fx fy cx cy k1 k2 p1 p2 k3', found {}", line.fields.size()));
  static constexpr const char* kNames[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  double v[9];
  for (size_t i = 0; i < 9; ++i) v[i] = parse_finite(calib_txt, line.number, kNames[i], line.fields[i]);
  try {
    return CameraModel::radtan({v[0], v[1], v[2], v[3], sensor.width, sensor.height}, v[4], v[5], v[6], v[7], v[8]);
  } catch (const std::invalid_argument& e) {
    throw_at_line(calib_txt, line.number, e.what());
  }
}

TumVieCamera read_tum_vie_calibration(const std::filesystem::path& json_path, size_t index) {
  const nlohmann::json document = read_json_file(json_path);
  const JsonNode root(json_path, document);
  const JsonNode value0 = root["value0"];

  const JsonNode camera = value0["intrinsics"][index];
  const JsonNode resolution = value0["resolution"][index];
  const std::string type = camera["camera_type"].string();
  const JsonNode k = camera["intrinsics"];
  // Event coordinates are 16-bit, so no sensor is wider than 65536 pixels.
  const PinholeIntrinsics intrinsics{k["fx"].number(),
                                     k["fy"].number(),
                                     k["cx"].number(),
                                     k["cy"].number(),
                                     resolution[size_t{0}].positive_integer(65536),
                                     resolution[size_t{1}].positive_integer(65536)};

  auto model = [&]() {
    try {
      if (type == "kb4")
        return CameraModel::equidistant(intrinsics, k["k1"].number(), k["k2"].number(), k["k3"].number(),
                                        k["k4"].number());
      if (type == "pinhole") return CameraModel::pinhole(intrinsics);
    } catch (const std::invalid_argument& e) {
      k.fail(fmt::format("'{}': {}", k.path(), e.what()));
    }
    camera["camera_type"].fail(
        fmt::format("'{}' is '{}'; only 'kb4' and 'pinhole' are read", camera["camera_type"].path(), type));
  };

  const JsonNode pose = value0["T_imu_cam"][index];
  const Eigen::Quaterniond q(pose["qw"].number(), pose["qx"].number(), pose["qy"].number(), pose["qz"].number());
  if (!(q.norm() > 1e-12)) pose.fail(fmt::format("'{}' has a zero-norm quaternion", pose.path()));
  const Eigen::Vector3d t(pose["px"].number(), pose["py"].number(), pose["pz"].number());
  return TumVieCamera{model(), make_pose(rotation_from_quaternion(q), t)};
}

}  // namespace e2egs::host
