#pragma once
// Rectification of event coordinates: a table from each pixel of the distorted sensor to its
// position in a target pinhole camera, built once per calibration, then applied to every event
// (events carry integer pixels, so the table covers all the mapping there is to compute).

#include "host/camera/camera_model.hpp"
#include "host/events/event_stream.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace e2egs::host {

struct UndistortionMap {
  SensorSize sensor;          // the distorted sensor: the table is sensor.width x sensor.height
  PinholeIntrinsics target;   // the rectified camera, whose pixels the table holds
  // Rectified position (column, row) of sensor pixel (c, r) at [r * sensor.width + c]; NaN in
  // both where the pixel cannot be undistorted or its nearest rectified pixel lies outside the
  // target image.
  std::vector<float> x;
  std::vector<float> y;

  size_t index(uint32_t column, uint32_t row) const noexcept { return size_t{row} * sensor.width + column; }
  bool valid(uint32_t column, uint32_t row) const noexcept { return !std::isnan(x[index(column, row)]); }
  size_t valid_count() const noexcept;
};

// Nearest pixel of a rectified coordinate: floor(v + 0.5), i.e. halves round up. The table's
// inside test and undistort_events both use it, so they agree to the last bit.
inline int64_t nearest_pixel(float v) noexcept { return static_cast<int64_t>(std::floor(v + 0.5f)); }

// The table for `camera`'s sensor (camera.intrinsics().width x height) into `target`: sensor
// pixel -> camera.unproject -> target.to_pixel. Pass camera.intrinsics() as the target to keep
// the focal length and principal point and drop the distortion.
UndistortionMap build_undistortion_map(const CameraModel& camera, const PinholeIntrinsics& target);

// Moves every event to its nearest rectified pixel, in place, and drops the events whose pixel
// is not valid in the table (or not on the sensor); time order and polarities are kept, and
// events.sensor becomes the target size. Returns how many were dropped. Throws
// std::invalid_argument when events.sensor is not map.sensor or the target is more than 65536
// pixels a side (event coordinates are 16-bit).
size_t undistort_events(EventStream& events, const UndistortionMap& map);

}  // namespace e2egs::host
