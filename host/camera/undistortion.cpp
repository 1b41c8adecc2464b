#include "host/camera/undistortion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace e2egs::host {

size_t UndistortionMap::valid_count() const noexcept {
  return static_cast<size_t>(std::count_if(x.begin(), x.end(), [](float v) { return !std::isnan(v); }));
}

UndistortionMap build_undistortion_map(const CameraModel& camera, const PinholeIntrinsics& target) {
  UndistortionMap map;
  map.sensor = {camera.intrinsics().width, camera.intrinsics().height};
  map.target = target;
  const size_t pixels = size_t{map.sensor.width} * map.sensor.height;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  map.x.assign(pixels, kNaN);
  map.y.assign(pixels, kNaN);
  for (uint32_t row = 0; row < map.sensor.height; ++row) {
    for (uint32_t column = 0; column < map.sensor.width; ++column) {
      const auto ray = camera.unproject(Eigen::Vector2d(column, row));
      if (!ray) continue;
      const Eigen::Vector2d rectified = target.to_pixel(ray->head<2>());
      const float fx = static_cast<float>(rectified.x());
      const float fy = static_cast<float>(rectified.y());
      const int64_t c = nearest_pixel(fx);
      const int64_t r = nearest_pixel(fy);
      if (c < 0 || r < 0 || c >= int64_t{target.width} || r >= int64_t{target.height}) continue;
      map.x[map.index(column, row)] = fx;
      map.y[map.index(column, row)] = fy;
    }
  }
  return map;
}

size_t undistort_events(EventStream& events, const UndistortionMap& map) {
  if (!(events.sensor == map.sensor))
    throw std::invalid_argument(fmt::format("events are from a {}x{} sensor, the undistortion map is for {}x{}",
                                            events.sensor.width, events.sensor.height, map.sensor.width,
                                            map.sensor.height));
  if (map.target.width > 65536 || map.target.height > 65536)
    throw std::invalid_argument("the rectified image is too large for 16-bit event coordinates");
  size_t kept = 0;
  for (size_t i = 0; i < events.size(); ++i) {
    const uint32_t column = events.x[i];
    const uint32_t row = events.y[i];
    if (column >= map.sensor.width || row >= map.sensor.height) continue;  // not on the sensor
    const size_t k = map.index(column, row);
    if (std::isnan(map.x[k])) continue;
    events.t[kept] = events.t[i];
    events.x[kept] = static_cast<uint16_t>(nearest_pixel(map.x[k]));
    events.y[kept] = static_cast<uint16_t>(nearest_pixel(map.y[k]));
    events.p[kept] = events.p[i];
    ++kept;
  }
  const size_t dropped = events.size() - kept;
  events.t.resize(kept);
  events.x.resize(kept);
  events.y.resize(kept);
  events.p.resize(kept);
  events.sensor = {map.target.width, map.target.height};
  return dropped;
}

}  // namespace e2egs::host
