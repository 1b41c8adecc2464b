#pragma once
// Priors on the trajectory's knots, for SplatTrainer's pose_priors: the precision of a motion
// prior from its sigmas, and the smoothness prior of bundle adjustment. Tracking holds the new
// knot near constant velocity because a sideways step and a pan look alike to the event loss in
// one chunk (docs/reconstruction-log.md); bundle adjustment meets the same ambiguity over
// its window, and with free poses and no prior it drifts (measured: 4.0% against 2.6% frozen on
// the tiny room). The smoothness prior pulls each knot it moves towards the geodesic between its
// neighbours, so that the poses move only where the events of several chunks agree.

#include "host/geometry/knot_trajectory.hpp"
#include "host/train/splat_trainer.hpp"

#include <cstdint>
#include <vector>

namespace e2egs::host::pipeline {

// The precision P of a prior 1/2 xi^T P xi on xi = [rho; theta] (camera frame): weight / sigma^2 per
// axis, sigma_translation in scene units, sigma_rotation in degrees, with the stiffness along the
// two directions that move the image centre times `flow_stiffness`. Those directions are where the
// events see a knot best: the image-centre flow of a point at `depth` is f (rho_x / d + theta_y,
// rho_y / d - theta_x), while the other combinations of a sideways step and a pan (rho_x / d -
// theta_y, rho_y / d + theta_x) only show in parallax. In the whitened coordinates z (|z|^2 / 2 the
// diagonal prior's energy) the flows lie along unit vectors u_x, u_y, and
//   P = S (I - (1 - flow_stiffness) (u_x u_x^T + u_y u_y^T)) S,  S = diag(sqrt(weight) / sigma):
// flow_stiffness = 1 is the diagonal prior, 0 leaves the flows free. Throws std::invalid_argument
// unless weight >= 0, both sigmas and depth are positive and flow_stiffness >= 0 (all finite).
Matrix6d motion_prior_precision(double weight, double sigma_translation, double sigma_rotation_deg,
                                double flow_stiffness = 1.0, double depth = 1.0);

// P with the translation across `step` (a knot's direction of travel, camera frame) scaled by
// heading_stiffness and the rotation by rotation_stiffness, the speed (the translation along it)
// kept: A P A, A = diag(d d^T + sqrt(h) (I - d d^T), sqrt(r) I), d = step / |step|. Tracking's
// constant-velocity prior holds the speed, which the events do not fix, and with one stiffness it
// also holds the heading and the turn (docs/reconstruction-log.md). Both 1, or a step shorter than
// 1e-12, return P itself. Throws std::invalid_argument unless both are finite and >= 0.
Matrix6d speed_held_precision(const Matrix6d& precision, const Eigen::Vector3d& step, double heading_stiffness,
                              double rotation_stiffness);

// P with the stiffness of the rotation about the optical axis (theta_z, the roll) times
// roll_stiffness: B P B, B = diag(1, 1, 1, 1, 1, sqrt(s)). A roll moves no image point at the centre
// and the corners most; the truth's roll is what the constant-angular-velocity mean pulls straight
// where the events hold it weakly (docs/reconstruction-log.md). 1 returns P itself. Throws
// std::invalid_argument unless roll_stiffness is finite and >= 0.
Matrix6d roll_scaled_precision(const Matrix6d& precision, double roll_stiffness);

// A constant-velocity step (Delta = T_k T_{k-1}^-1 of T_cw knots, so its rotation vector is in the
// camera frame) with its rotation about the optical axis (theta_z, the roll) scaled by 1 - decay and
// its translation kept: tracking's seed then expects the camera to stop rolling unless the events
// keep it rolling. Decay 0 returns the step itself. Throws std::invalid_argument unless decay is in
// [0, 1].
Eigen::Isometry3d roll_decayed_step(const Eigen::Isometry3d& step, double decay);

// A constant-velocity step's twist (Log(T_k T_{k-1}^-1) of T_cw knots, [rho; theta] in the camera
// frame) with the rotation rate's trend carried on: theta + fraction (theta - theta_earlier) / chunks,
// theta_earlier the rotation of the step `chunks` knot intervals before; the translation is kept.
// Fraction 1 continues a constant angular acceleration about a fixed camera axis exactly; 0 returns
// the step itself. The constant-velocity seed under-follows a pan that speeds up or slows down
// (docs/reconstruction-log.md, stop 49); carried on for the translation too, the trend runs the
// vertical step off along the step-for-tilt combination the events do not see (stop 15). Throws
// std::invalid_argument unless fraction is finite and >= 0 and chunks >= 1.
Vector6d rotation_trend_step(const Vector6d& step, const Vector6d& earlier_step, double fraction, uint32_t chunks);

// For every knot k in [first_knot, last_knot] with a neighbour on both sides (1 <= k < size - 1),
// a prior with mean at fraction (t_k - t_{k-1}) / (t_{k+1} - t_{k-1}) of the geodesic from knot
// k - 1 to knot k + 1, at the current knots: zero on a constant-velocity trajectory. The caller
// rebuilds them each step; within a step the means are constants (the neighbours are not pulled
// by them), so this is an iterative smoother, not the gradient of a second-difference energy.
// cross_stiffness scales the translation's stiffness across the neighbours' step (d, the translation
// of T_{k+1} T_{k-1}^-1 in the camera frame: the direction of travel), so that below 1 the prior
// holds the speed more than the heading: P_k = A P A with A = diag(d d^T + sqrt(c) (I - d d^T), I).
// 1 (or a step shorter than 1e-12) gives `precision` itself. Throws std::invalid_argument unless
// cross_stiffness is finite and >= 0.
// `reach` sets each part's mean: at 1 the neighbours' geodesic as above, at 2 the cubic through the
// knots up to two either side (Lagrange in time, in the tangent space at knot k - 1; a quadratic
// where the path ends on one side; the geodesic with only one knot either side), zero on a
// trajectory whose twist is a cubic in time, so that a constant acceleration is not pulled straight.
// The parts are the translation along d (the speed), across it (the heading; all of it for a knot
// whose neighbours do not move) and the rotation;
// parts of one reach share one prior, P_k projected on them (the cross terms between parts of
// different reaches are dropped; they are zero for a diagonal P with isotropic translation).
// Measured: the geodesic moves a bundle adjustment started at the true poses, on a map built at
// them, 2.2% of the path off the truth; the cubic for all parts 1.2%, and from the pose-free start
// it lets the speed fade (docs/reconstruction-log.md). Throws std::invalid_argument unless every
// reach is 1 or 2.
// `roll` is the reach of the rotation about the optical axis (theta_z), which no translation mimics
// in the image centre; 0: the rotation's.
struct SmoothingReach {
  uint32_t heading = 1, speed = 1, rotation = 1, roll = 0;
};
std::vector<TrainingStepSettings::PosePrior> smoothness_priors(const KnotTrajectory& trajectory, size_t first_knot,
                                                               size_t last_knot, const Matrix6d& precision,
                                                               double cross_stiffness = 1.0,
                                                               const SmoothingReach& reach = {});

}  // namespace e2egs::host::pipeline
