#pragma once
// A roll-rate correction for a bundle adjustment's window by ray focus (the space sweep of
// host/pipeline/event_depth.hpp). Within one chunk a roll error moves the image corners by a
// fraction of a pixel and the centre not at all, so tracking keeps the roll rate of its
// constant-velocity seed, and the map built along a drifting roll agrees with it. Over a window of
// chunks the events' rays meet at one depth only at the right roll, and no translation mimics a
// roll about the image centre (docs/reconstruction-log.md).

#include "host/geometry/knot_trajectory.hpp"
#include "host/pipeline/event_depth.hpp"

#include <cstdint>

namespace e2egs::host::pipeline {

struct RollSweepSettings {
  EventDepthSettings sweep;  // depth range, planes and event stride of each evaluation (focus only)
  double max_rate = 0.0;     // the search's bracket either side of the current knots, radians per second
  uint32_t evaluations = 16;  // of the focus, the current knots' included
};

struct RollSweepResult {
  double rate = 0.0;  // radians per second (0: the current knots focus best)
  double focus = 0.0, focus_before = 0.0;  // at the result and at the current knots
  uint32_t evaluations = 0;
};

// `trajectory` with knots first_knot..last_knot rolled about their optical axes by
// rate * (t_j - t_first_knot) (a left perturbation of T_cw), and the knots after last_knot by
// last_knot's roll, so that the path stays continuous. Throws std::out_of_range for a knot past
// the end and std::invalid_argument for first_knot > last_knot.
KnotTrajectory rolled(const KnotTrajectory& trajectory, size_t first_knot, size_t last_knot, double rate);

// The roll rate over knots first_knot..last_knot under which the events [first, last) focus best
// in the view at t_reference (golden-section search over [-max_rate, max_rate]); 0 when none
// focuses better than the current knots. Throws std::invalid_argument for a negative or non-finite
// max_rate or fewer than three evaluations.
RollSweepResult sweep_roll_rate(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                                const KnotTrajectory& trajectory, size_t first_knot, size_t last_knot,
                                double t_reference, const RollSweepSettings& settings);

}  // namespace e2egs::host::pipeline
