#pragma once
// Adam for camera poses on SE(3), on the host in double precision (a few knots, 6 numbers each):
// the moments live in the tangent space of the left perturbation, and a step applies
// T <- Exp(-lr m_hat / (sqrt(v_hat) + eps)) T. Rotation (rad) and translation (scene units) share
// the learning rate, as in IncEventGS, unless translation_scale says otherwise: Adam's steps are
// about lr per component whatever the gradient's size, so with a shared rate a rotation step moves
// a point at depth d about d times as far in the image as a translation step does. An epsilon near
// the gradients' size makes the steps of the components whose gradient is smaller than that
// proportional to it instead (SGD-like), where Adam's would be about lr whatever the pull.

#include "host/geometry/se3.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace e2egs::host {

struct PoseAdamSettings {
  double learning_rate = 1e-4;
  double beta1 = 0.9, beta2 = 0.999;
  double epsilon = 1e-8;
  double translation_scale = 1.0;  // the translation components' steps are this times lr (scene units)
};

class PoseAdam {
 public:
  explicit PoseAdam(PoseAdamSettings settings = {}) : settings_(settings) {}

  // One step for pose `k` (state is created on first use). A non-finite gradient is skipped and
  // reported by returning false.
  // `epsilon` overrides the settings' for this step: one pose's state serves stages that want
  // different steps (tracking's, normalised; bundle adjustment's, see lr.pose_epsilon).
  bool step(size_t k, const Vector6d& gradient, Eigen::Isometry3d& T, double learning_rate, double epsilon);
  bool step(size_t k, const Vector6d& gradient, Eigen::Isometry3d& T, double learning_rate) {
    return step(k, gradient, T, learning_rate, settings_.epsilon);
  }
  bool step(size_t k, const Vector6d& gradient, Eigen::Isometry3d& T) {
    return step(k, gradient, T, settings_.learning_rate);
  }
  // Forgets the moments of pose k (a re-seeded knot starts fresh).
  void reset(size_t k);
  const PoseAdamSettings& settings() const noexcept { return settings_; }
  void set_translation_scale(double scale) { settings_.translation_scale = scale; }

 private:
  struct State {
    Vector6d m = Vector6d::Zero(), v = Vector6d::Zero();
    int steps = 0;
  };
  PoseAdamSettings settings_;
  std::vector<State> states_;
};

}  // namespace e2egs::host
