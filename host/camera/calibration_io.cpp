#include "host/camera/calibration_io.hpp"

#include "host/geometry/numeric_text.hpp"
#include "host/geometry/se3.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

namespace {

using nlohmann::json;

// A JSON value and the key path that reached it, for errors that name the key.
class Node {
 public:
  Node(const std::filesystem::path& file, const json& value, std::string path)
      : file_(file), value_(value), path_(std::move(path)) {}

  Node operator[](const char* key) const {
    const std::string path = path_.empty() ? key : path_ + "." + key;
    if (!value_.is_object())
      fail(fmt::format("{} is not an object, so key '{}' is missing", path_.empty() ? "the document" : "'" + path_ + "'",
                       path));
    const auto it = value_.find(key);
    if (it == value_.end()) fail(fmt::format("missing key '{}'", path));
    return Node(file_, *it, path);
  }

  Node operator[](size_t i) const {
    const std::string path = fmt::format("{}[{}]", path_, i);
    if (!value_.is_array()) fail(fmt::format("'{}' is not an array", path_));
    if (i >= value_.size()) fail(fmt::format("missing key '{}': '{}' has {} entries", path, path_, value_.size()));
    return Node(file_, value_[i], path);
  }

  double number() const {
    if (!value_.is_number()) fail(fmt::format("'{}' is not a number", path_));
    const double v = value_.get<double>();
    if (!std::isfinite(v)) fail(fmt::format("'{}' is not finite", path_));
    return v;
  }

  uint32_t positive_integer(uint32_t max) const {
    if (!value_.is_number_integer() || value_.get<int64_t>() < 1 || value_.get<int64_t>() > int64_t{max})
      fail(fmt::format("'{}' is not an integer in [1, {}]", path_, max));
    return static_cast<uint32_t>(value_.get<int64_t>());
  }

  std::string string() const {
    if (!value_.is_string()) fail(fmt::format("'{}' is not a string", path_));
    return value_.get<std::string>();
  }

  const std::string& path() const noexcept { return path_; }
  [[noreturn]] void fail(const std::string& what) const { throw_in_file(file_, what); }

 private:
  const std::filesystem::path& file_;
  const json& value_;
  std::string path_;
};

}  // namespace

TumVieCamera read_tum_vie_calibration(const std::filesystem::path& json_path, size_t index) {
  const MappedFile file(json_path);
  json document;
  try {
    document = json::parse(file.text().begin(), file.text().end());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number too large for a double
    throw_in_file(json_path, fmt::format("not valid JSON: {}", e.what()));
  }
  const Node root(json_path, document, "");
  const Node value0 = root["value0"];

  const Node camera = value0["intrinsics"][index];
  const Node resolution = value0["resolution"][index];
  const std::string type = camera["camera_type"].string();
  const Node k = camera["intrinsics"];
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

  const Node pose = value0["T_imu_cam"][index];
  const Eigen::Quaterniond q(pose["qw"].number(), pose["qx"].number(), pose["qy"].number(), pose["qz"].number());
  if (!(q.norm() > 1e-12)) pose.fail(fmt::format("'{}' has a zero-norm quaternion", pose.path()));
  const Eigen::Vector3d t(pose["px"].number(), pose["py"].number(), pose["pz"].number());
  return TumVieCamera{model(), make_pose(rotation_from_quaternion(q), t)};
}

}  // namespace e2egs::host
