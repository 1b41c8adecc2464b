#include "host/pipeline/sweep_motion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace e2egs::host::pipeline {

Eigen::VectorXd nelder_mead(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                            const Eigen::VectorXd& steps, uint32_t max_evaluations, double* best_value,
                            uint32_t* evaluations) {
  const Eigen::Index n = x0.size();
  std::vector<Eigen::VectorXd> x(size_t(n) + 1, x0);
  std::vector<double> value(size_t(n) + 1);
  uint32_t calls = 0;
  auto eval = [&](const Eigen::VectorXd& p) {
    ++calls;
    const double v = f(p);
    return std::isfinite(v) ? v : INFINITY;
  };
  value[0] = eval(x0);
  for (Eigen::Index i = 0; i < n; ++i) {
    x[size_t(i) + 1][i] += steps[i];
    value[size_t(i) + 1] = eval(x[size_t(i) + 1]);
  }
  std::vector<size_t> order(size_t(n) + 1);
  while (calls + 2 <= max_evaluations) {
    std::iota(order.begin(), order.end(), size_t{0});
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return value[a] < value[b]; });
    const size_t best = order.front(), worst = order.back(), second = order[order.size() - 2];
    if (value[worst] - value[best] <= 1e-12 * (std::abs(value[best]) + 1e-12)) break;  // flat simplex
    Eigen::VectorXd centroid = Eigen::VectorXd::Zero(n);
    for (size_t k = 0; k + 1 < order.size(); ++k) centroid += x[order[k]];
    centroid /= double(n);
    const Eigen::VectorXd reflected = centroid + (centroid - x[worst]);
    const double fr = eval(reflected);
    if (fr < value[best]) {
      const Eigen::VectorXd expanded = centroid + 2.0 * (centroid - x[worst]);
      const double fe = eval(expanded);
      if (fe < fr) x[worst] = expanded, value[worst] = fe;
      else x[worst] = reflected, value[worst] = fr;
      continue;
    }
    if (fr < value[second]) {
      x[worst] = reflected, value[worst] = fr;
      continue;
    }
    const bool outside = fr < value[worst];
    const Eigen::VectorXd contracted = outside ? Eigen::VectorXd(centroid + 0.5 * (reflected - centroid))
                                               : Eigen::VectorXd(centroid + 0.5 * (x[worst] - centroid));
    const double fc = eval(contracted);
    if (fc < (outside ? fr : value[worst])) {
      x[worst] = contracted, value[worst] = fc;
      continue;
    }
    for (size_t k = 1; k < order.size() && calls < max_evaluations; ++k) {  // shrink towards the best
      x[order[k]] = x[best] + 0.5 * (x[order[k]] - x[best]);
      value[order[k]] = eval(x[order[k]]);
    }
  }
  const size_t best = size_t(std::min_element(value.begin(), value.end()) - value.begin());
  if (best_value) *best_value = value[best];
  if (evaluations) *evaluations = calls;
  return x[best];
}

SweepMotionResult sweep_motion(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                               double t0, const SweepMotionSettings& s) {
  // Search coordinates: the twist over `unit` seconds in units of the first steps, so that one
  // simplex size fits both translation and rotation.
  const double rotation_step = s.rotation_step_deg * M_PI / 180.0;
  auto twist_of = [&](const Eigen::VectorXd& z) {
    Vector6d xi;
    xi << z.head<3>() * s.translation_step, z.tail<3>() * rotation_step;
    return Vector6d(xi / s.unit);
  };
  EventDepthSettings sweep = s.sweep;
  sweep.depth_map = false;  // only the focus is searched on
  const double t_reference =
      last > first ? events.t[first] + s.reference_fraction * (events.t[last - 1] - events.t[first]) : t0;
  auto focus_of = [&](const Vector6d& twist) {
    return event_depth(events, first, last, camera, [&](double t) { return se3_exp((t - t0) * twist); },
                       se3_exp((t_reference - t0) * twist), sweep)
        .focus;
  };
  SweepMotionResult result;
  result.still_focus = focus_of(Vector6d::Zero());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(6);
  double value = -result.still_focus, step = 1.0;
  uint32_t used = 1;
  for (uint32_t round = 0; round <= s.restarts && used < s.max_evaluations; ++round, step *= 0.5) {
    uint32_t calls = 0;
    double v = 0.0;
    const uint32_t budget = (s.max_evaluations - used) / (s.restarts + 1 - round);
    const Eigen::VectorXd next = nelder_mead([&](const Eigen::VectorXd& p) { return -focus_of(twist_of(p)); }, z,
                                             Eigen::VectorXd::Constant(6, step), std::max<uint32_t>(budget, 8), &v, &calls);
    used += calls;
    if (v < value) z = next, value = v;
  }
  result.twist = twist_of(z);
  result.focus = -value;
  result.evaluations = used;
  return result;
}

}  // namespace e2egs::host::pipeline
