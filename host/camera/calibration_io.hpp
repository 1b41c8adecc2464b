#pragma once
// Calibration files of the event datasets, read into CameraModel values.

#include "host/camera/camera_model.hpp"
#include "host/events/event_stream.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <filesystem>

namespace e2egs::host {

// ECD calib.txt: one data line "fx fy cx cy k1 k2 p1 p2 k3" (radtan, OpenCV order); '#' lines
// and blank lines are skipped. The file holds no image size, so the caller passes the sensor's.
// Throws InputError naming file:line for a line without exactly 9 numbers (with the count
// found), a non-finite value, a non-positive focal length, a second data line or none at all.
CameraModel read_ecd_calibration(const std::filesystem::path& calib_txt, SensorSize sensor);

struct TumVieCamera {
  CameraModel camera;             // Equidistant (Basalt "kb4") or pinhole
  Eigen::Isometry3d T_imu_camera;  // camera-to-IMU extrinsics, value0.T_imu_cam[i]
};

// TUM-VIE calibration JSON (Basalt layout), camera `index` (TUM-VIE: 0, 1 the frame cameras, 2, 3
// the left and right event cameras):
//   value0.intrinsics[i].camera_type   "kb4" (also read: "pinhole")
//   value0.intrinsics[i].intrinsics    {fx, fy, cx, cy, k1, k2, k3, k4}
//   value0.resolution[i]               [width, height]
//   value0.T_imu_cam[i]                {px, py, pz, qx, qy, qz, qw}
// Throws InputError naming the file and the JSON key path (e.g.
// "value0.intrinsics[2].intrinsics.k3") for a missing key, a value of the wrong type, an index
// past the end of an array, or invalid JSON.
TumVieCamera read_tum_vie_calibration(const std::filesystem::path& json_path, size_t index);

}  // namespace e2egs::host
