#include "host/pipeline/roll_sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace e2egs::host::pipeline {

KnotTrajectory rolled(const KnotTrajectory& trajectory, size_t first_knot, size_t last_knot, double rate) {
  if (first_knot > last_knot)
    throw std::invalid_argument(fmt::format("roll sweep: knots {} to {}", first_knot, last_knot));
  if (last_knot >= trajectory.size())
    throw std::out_of_range(fmt::format("roll sweep: knot {} of {}", last_knot, trajectory.size()));
  KnotTrajectory out = trajectory;
  const double t_first = trajectory.time(first_knot), t_last = trajectory.time(last_knot);
  for (size_t j = first_knot; j < trajectory.size(); ++j) {
    Vector6d delta = Vector6d::Zero();
    delta[5] = rate * (std::min(trajectory.time(j), t_last) - t_first);
    out.set_knot(j, perturb(delta, trajectory.knot(j)));
  }
  return out;
}

RollSweepResult sweep_roll_rate(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                                const KnotTrajectory& trajectory, size_t first_knot, size_t last_knot,
                                double t_reference, const RollSweepSettings& settings) {
  if (!(std::isfinite(settings.max_rate) && settings.max_rate >= 0) || settings.evaluations < 3)
    throw std::invalid_argument(fmt::format("roll sweep: max rate {}, {} evaluations", settings.max_rate,
                                            settings.evaluations));
  EventDepthSettings sweep = settings.sweep;
  sweep.depth_map = false;
  RollSweepResult result;
  auto focus_at = [&](double rate) {
    ++result.evaluations;
    const KnotTrajectory candidate = rolled(trajectory, first_knot, last_knot, rate);
    const double focus = event_depth(events, first, last, camera, [&](double t) { return candidate.pose_at(t); },
                                     candidate.pose_at(t_reference), sweep)
                             .focus;
    return std::isfinite(focus) ? focus : -INFINITY;
  };
  result.focus_before = result.focus = focus_at(0.0);
  if (settings.max_rate == 0.0) return result;
  // Golden-section search for the maximum; the best point seen is kept.
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = -settings.max_rate, b = settings.max_rate;
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = focus_at(x1), f2 = focus_at(x2);
  auto keep = [&](double x, double f) {
    if (f > result.focus) result.focus = f, result.rate = x;
  };
  keep(x1, f1), keep(x2, f2);
  while (result.evaluations < settings.evaluations) {
    if (f1 >= f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - ratio * (b - a);
      f1 = focus_at(x1);
      keep(x1, f1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + ratio * (b - a);
      f2 = focus_at(x2);
      keep(x2, f2);
    }
  }
  return result;
}

}  // namespace e2egs::host::pipeline
