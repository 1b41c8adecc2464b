#pragma once
// Realistic calibrations the camera tests share: ECD DAVIS240C (radtan) and a TUM-VIE-like
// event camera (Kannala-Brandt kb4, 1280x720).

#include "host/camera/camera_model.hpp"

namespace e2egs::testing {

inline host::CameraModel davis240c() {
  return host::CameraModel::radtan({199.0, 199.0, 132.0, 110.0, 240, 180}, -0.368, 0.150, -0.0003, -0.0003, 0.0);
}

inline host::CameraModel tum_vie_kb4() {
  return host::CameraModel::equidistant({1050.0, 1050.0, 640.0, 360.0, 1280, 720}, -0.02, 0.03, -0.01, 0.002);
}

}  // namespace e2egs::testing
