#include "host/geometry/trajectory.hpp"

#include "host/geometry/se3.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace e2egs::host {

Trajectory::Trajectory(std::vector<StampedPose> poses) {
  poses_.reserve(poses.size());
  for (const StampedPose& pose : poses) push_back(pose);
}

void Trajectory::push_back(const StampedPose& pose) {
  if (!std::isfinite(pose.t)) throw std::invalid_argument(fmt::format("pose time {} is not finite", pose.t));
  if (!poses_.empty() && !(pose.t > poses_.back().t))
    throw std::invalid_argument(
        fmt::format("pose time {:.9f} s is not later than the previous pose's {:.9f} s", pose.t, poses_.back().t));
  poses_.push_back(pose);
}

std::vector<double> Trajectory::times() const {
  std::vector<double> t(poses_.size());
  for (size_t i = 0; i < poses_.size(); ++i) t[i] = poses_[i].t;
  return t;
}

double Trajectory::start_time() const {
  if (poses_.empty()) throw std::out_of_range("the trajectory is empty");
  return poses_.front().t;
}

double Trajectory::end_time() const {
  if (poses_.empty()) throw std::out_of_range("the trajectory is empty");
  return poses_.back().t;
}

Eigen::Isometry3d Trajectory::pose_at(double t, OutOfRange outside) const {
  if (!std::isfinite(t)) throw std::invalid_argument(fmt::format("pose time {} is not finite", t));
  const double first = start_time();
  const double last = end_time();
  // Segment i runs from pose i to pose i + 1; tau may leave [0, 1] only when extrapolating.
  auto along = [&](size_t i) {
    const StampedPose& a = poses_[i];
    const StampedPose& b = poses_[i + 1];
    return interpolate(a.T_world_camera, b.T_world_camera, (t - a.t) / (b.t - a.t));
  };
  if (t < first || t > last) {
    switch (outside) {
      case OutOfRange::Throw:
        throw std::out_of_range(
            fmt::format("time {:.9f} s lies outside the trajectory's span [{:.9f}, {:.9f}] s", t, first, last));
      case OutOfRange::Clamp:
        return t < first ? poses_.front().T_world_camera : poses_.back().T_world_camera;
      case OutOfRange::Extrapolate:
        if (poses_.size() == 1) return poses_.front().T_world_camera;
        return along(t < first ? 0 : poses_.size() - 2);
    }
  }
  if (t == last) return poses_.back().T_world_camera;
  // First pose later than t; the one before it is at or before t.
  const auto next = std::upper_bound(poses_.begin(), poses_.end(), t,
                                     [](double time, const StampedPose& pose) { return time < pose.t; });
  const size_t i = static_cast<size_t>(next - poses_.begin()) - 1;
  if (poses_[i].t == t) return poses_[i].T_world_camera;
  return along(i);
}

std::vector<std::pair<size_t, size_t>> associate(std::span<const double> a_times, std::span<const double> b_times,
                                                 double max_dt) {
  if (!std::is_sorted(a_times.begin(), a_times.end()) || !std::is_sorted(b_times.begin(), b_times.end()))
    throw std::invalid_argument("associate: timestamps must be sorted");
  // evo: "snd_longer = len(traj_2) > len(traj_1)"; the shorter list is walked.
  const bool b_longer = b_times.size() > a_times.size();
  const std::span<const double> shorter = b_longer ? a_times : b_times;
  const std::span<const double> longer = b_longer ? b_times : a_times;

  std::vector<std::pair<size_t, size_t>> pairs;
  if (longer.empty()) return pairs;
  for (size_t s = 0; s < shorter.size(); ++s) {
    const double stamp = shorter[s];
    // In a sorted list the nearest stamp is the first one >= stamp or the one before it.
    const auto at_or_after = std::lower_bound(longer.begin(), longer.end(), stamp);
    size_t best = static_cast<size_t>(at_or_after - longer.begin());
    double best_diff = best < longer.size() ? std::abs(longer[best] - stamp) : INFINITY;
    // Ties go to the earliest index, as numpy.argmin: repeated stamps, or distinct stamps whose
    // rounded differences happen to be equal. Differences only grow further out, so stop there.
    while (best > 0 && std::abs(longer[best - 1] - stamp) <= best_diff) {
      --best;
      best_diff = std::abs(longer[best] - stamp);
    }
    if (best_diff <= max_dt) pairs.emplace_back(b_longer ? s : best, b_longer ? best : s);
  }
  return pairs;
}

}  // namespace e2egs::host
