#pragma once
// CPU reference of one training objective evaluation: two renders at interpolated poses inside a
// chunk, event synthesis, the E2EGS loss, and every gradient (Gaussians and both knots).
//
//   T_a = interpolate_pose(T_cw0, T_cw1, tau0), T_b = interpolate_pose(T_cw0, T_cw1, tau1),
//   I0 = render(T_a), I1 = render(T_b), E_hat = L(I1) - L(I0), loss = event_loss(E_hat, E, ...).
// Conventions as in splat_reference.hpp, loss_reference.hpp and pose_reference.hpp.

#include "tests/reference/loss_reference.hpp"
#include "tests/reference/pose_reference.hpp"
#include "tests/reference/splat_reference.hpp"

#include <vector>

namespace e2egs::reference {

struct ObjectiveInputs {
  Camera camera;
  RenderOptions render;  // background and alpha threshold for both renders
  LogMode log_mode = LogMode::kLinLog;
  Image events;  // measured E
  Image edges;   // M in [0, 1]
  Image mask;    // m in {0, 1}; empty = every pixel
  double beta = 0.0, lambda = 0.0;
};

struct ObjectiveResult {
  LossResult loss;  // loss.total is the objective
  RenderResult render0, render1;
  Image events_hat;
  std::vector<GaussianGradient> gaussians;  // summed over both renders
  KnotGradients knots;
  host::Vector6d pose0 = host::Vector6d::Zero(), pose1 = host::Vector6d::Zero();  // per render, before the knots
};

// Requires 0 <= tau0 < tau1 <= 1 (not checked: extrapolation is differentiated just as well).
ObjectiveResult training_objective(const std::vector<Gaussian>& gaussians, const Eigen::Isometry3d& T_cw0,
                                   const Eigen::Isometry3d& T_cw1, double tau0, double tau1,
                                   const ObjectiveInputs& inputs);

}  // namespace e2egs::reference
