#pragma once
// The camera's first motion from events alone: the constant-velocity twist under which the
// events' viewing rays meet best in a space sweep of the middle view (the focus of
// host/pipeline/event_depth.hpp). Unlike the generative event loss, whose first-order term is the
// same for a motion and its mirror with the scene's contrast negated, and nearly the same for a
// sideways step and a pan, ray focus needs the rays of one edge to cross at one depth: a mirrored
// motion, a pan for a step, or a wrong translation scale (against the sweep's depth range)
// defocus them (docs/reconstruction-log.md).

#include "host/geometry/se3.hpp"
#include "host/pipeline/event_depth.hpp"

#include <cstdint>

namespace e2egs::host::pipeline {

struct SweepMotionSettings {
  EventDepthSettings sweep;         // depth range, planes, event stride of each evaluation (focus only)
  double translation_step = 0.02;   // the search's first step, scene units per `unit` seconds
  double rotation_step_deg = 0.5;   // degrees per `unit` seconds
  double unit = 0.05;               // seconds (a chunk)
  uint32_t max_evaluations = 600;
  uint32_t restarts = 2;            // Nelder-Mead restarts from the best point, each with half the steps
  // The swept view, as a fraction of the events' span: the middle keeps the warps symmetric in
  // time (from the first view, a spurious roll and forward motion focus better than the truth).
  double reference_fraction = 0.5;
};

struct SweepMotionResult {
  Vector6d twist = Vector6d::Zero();  // [rho; theta] per second: T_cw(t) = Exp((t - t0) twist)
  double focus = 0.0, still_focus = 0.0;  // at the result and at no motion
  uint32_t evaluations = 0;
};

// Events [first, last) of the stream, the first view at time t0 (the identity).
SweepMotionResult sweep_motion(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                               double t0, const SweepMotionSettings& settings);

// Minimises f over R^n from x0 with the axis steps of `steps` as the first simplex (Nelder-Mead,
// the standard coefficients 1, 2, 0.5, 0.5), at most `max_evaluations` calls; returns the best
// point. Exposed for its test.
Eigen::VectorXd nelder_mead(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                            const Eigen::VectorXd& steps, uint32_t max_evaluations, double* best_value = nullptr,
                            uint32_t* evaluations = nullptr);

}  // namespace e2egs::host::pipeline
