#pragma once
// The simulated camera's motion: cubic Hermite splines (Catmull-Rom tangents over non-uniform
// times) through keyframe positions, look-at targets and roll, so that position and orientation
// are C1 and velocities are smooth. Camera axes follow OpenCV (x right, y down, z forward); the
// world's y axis points up.

#include "host/sim/scene.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace e2egs::host::sim {

class CameraPath {
 public:
  // Throws InputError when a keyframe looks straight up or down (the roll reference is lost).
  explicit CameraPath(std::vector<Keyframe> keyframes);
  // Camera-to-world pose at time t, clamped to the keyframes' span.
  Eigen::Isometry3d pose_at(double t) const;
  double start() const { return keys_.front().t; }
  double end() const { return keys_.back().t; }

 private:
  std::vector<Keyframe> keys_;
};

}  // namespace e2egs::host::sim
