#include "host/sim/camera_path.hpp"

#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace e2egs::host::sim {
namespace {

const Eigen::Vector3d kWorldUp = Eigen::Vector3d::UnitY();

template <typename T>
T hermite(const T& p0, const T& p1, const T& m0, const T& m1, double h, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * m1;
}

// Orientation looking from `position` at `target`, rolled by `roll` radians about the view axis.
Eigen::Matrix3d look_at(const Eigen::Vector3d& position, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d forward = (target - position).normalized();
  const Eigen::Vector3d right = forward.cross(kWorldUp).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = forward;
  return r * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace

CameraPath::CameraPath(std::vector<Keyframe> keyframes) : keys_(std::move(keyframes)) {
  if (keys_.size() < 2) throw InputError("a camera path needs at least two keyframes");
  for (size_t i = 0; i < keys_.size(); ++i) {
    const Eigen::Vector3d forward = (keys_[i].look_at - keys_[i].position).normalized();
    if (std::fabs(forward.dot(kWorldUp)) > 0.99)
      throw InputError(fmt::format("keyframes[{}] looks straight up or down, which leaves its roll undefined", i));
    if (i > 0 && !(keys_[i].t > keys_[i - 1].t)) throw InputError("keyframe times must increase");
  }
}

Eigen::Isometry3d CameraPath::pose_at(double t) const {
  t = std::clamp(t, start(), end());
  const auto upper = std::upper_bound(keys_.begin(), keys_.end(), t, [](double v, const Keyframe& k) { return v < k.t; });
  const size_t i1 = std::min<size_t>(std::max<ptrdiff_t>(upper - keys_.begin(), 1), keys_.size() - 1);
  const size_t i0 = i1 - 1;
  const double h = keys_[i1].t - keys_[i0].t;
  const double s = (t - keys_[i0].t) / h;

  // Catmull-Rom tangent at keyframe i (one-sided at the ends).
  auto tangent = [&](size_t i, auto member) {
    const size_t a = i == 0 ? 0 : i - 1;
    const size_t b = std::min(i + 1, keys_.size() - 1);
    return ((keys_[b].*member) - (keys_[a].*member)) / (keys_[b].t - keys_[a].t);
  };
  const Eigen::Vector3d position = hermite<Eigen::Vector3d>(keys_[i0].position, keys_[i1].position,
                                                           tangent(i0, &Keyframe::position),
                                                           tangent(i1, &Keyframe::position), h, s);
  const Eigen::Vector3d target = hermite<Eigen::Vector3d>(keys_[i0].look_at, keys_[i1].look_at,
                                                         tangent(i0, &Keyframe::look_at),
                                                         tangent(i1, &Keyframe::look_at), h, s);
  const double roll = hermite<double>(keys_[i0].roll_degrees, keys_[i1].roll_degrees,
                                      tangent(i0, &Keyframe::roll_degrees), tangent(i1, &Keyframe::roll_degrees), h, s);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = look_at(position, target, roll * M_PI / 180.0);
  pose.translation() = position;
  return pose;
}

}  // namespace e2egs::host::sim
