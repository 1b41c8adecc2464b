#pragma once
// Filling the pose and pinhole fields that several kernels' push-constant structs share
// (rotation[9] row-major, translation[3], fx, fy, cx, cy).

#include <Eigen/Geometry>

namespace e2egs::host {

template <typename Push>
void write_rigid_transform(Push& push, const Eigen::Isometry3d& transform) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) push.rotation[3 * r + c] = static_cast<float>(transform.linear()(r, c));
    push.translation[r] = static_cast<float>(transform.translation()[r]);
  }
}

template <typename Push>
void write_pinhole(Push& push, double fx, double fy, double cx, double cy) {
  push.fx = static_cast<float>(fx);
  push.fy = static_cast<float>(fy);
  push.cx = static_cast<float>(cx);
  push.cy = static_cast<float>(cy);
}

}  // namespace e2egs::host
