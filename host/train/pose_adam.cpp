#include "host/train/pose_adam.hpp"

#include <cmath>

namespace e2egs::host {

bool PoseAdam::step(size_t k, const Vector6d& gradient, Eigen::Isometry3d& T, double learning_rate,
                    double epsilon) {
  if (!gradient.allFinite()) return false;
  if (states_.size() <= k) states_.resize(k + 1);
  State& s = states_[k];
  ++s.steps;
  s.m = settings_.beta1 * s.m + (1.0 - settings_.beta1) * gradient;
  s.v = settings_.beta2 * s.v + (1.0 - settings_.beta2) * gradient.cwiseProduct(gradient);
  const Vector6d m_hat = s.m / (1.0 - std::pow(settings_.beta1, s.steps));
  const Vector6d v_hat = s.v / (1.0 - std::pow(settings_.beta2, s.steps));
  Vector6d delta = -learning_rate * m_hat.array() / (v_hat.array().sqrt() + epsilon);
  delta.head<3>() *= settings_.translation_scale;
  T = perturb(delta, T);
  return true;
}

void PoseAdam::reset(size_t k) {
  if (k < states_.size()) states_[k] = State{};
}

}  // namespace e2egs::host
