// The roll-rate sweep of a bundle adjustment's window (host/pipeline/roll_sweep.hpp): knots rolled
// about their optical axes in proportion to time, and the rate that makes the events' rays meet,
// on points at known depths seen by a camera that steps sideways while it rolls.

#include "host/pipeline/roll_sweep.hpp"

#include "host/geometry/se3.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::KnotTrajectory;
using host::pipeline::rolled;
using host::pipeline::RollSweepSettings;
using host::pipeline::sweep_roll_rate;

const host::PinholeCamera kCamera{100.0f, 100.0f, 47.5f, 35.5f, 96, 72};
constexpr double kDuration = 0.5, kKnotInterval = 0.05;
constexpr double kTrueRollRate = 12.0 * M_PI / 180.0;  // radians per second

// World-to-camera at time t: a 0.5 m step along x over the run while the camera rolls at
// kTrueRollRate about its optical axis.
Eigen::Isometry3d camera_at(double t) {
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = Eigen::AngleAxisd(kTrueRollRate * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_wc.translation() = Eigen::Vector3d(t / kDuration * 0.5, 0.0, 0.0);
  return T_wc.inverse(Eigen::Isometry);
}

KnotTrajectory true_knots() {
  KnotTrajectory knots;
  for (int k = 0; k * kKnotInterval <= kDuration + 1e-9; ++k)
    knots.add_knot(k * kKnotInterval, camera_at(k * kKnotInterval));
  return knots;
}

// Points at 2-5 m over the middle view, each firing an event where it projects every 0.5 ms.
host::EventStream make_events(uint64_t seed) {
  host::EventStream events;
  events.sensor = {kCamera.width, kCamera.height};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(4.0, kCamera.width - 4.0), v(4.0, kCamera.height - 4.0);
  std::uniform_real_distribution<double> depth(2.0, 5.0);
  const Eigen::Isometry3d T_wc_middle = camera_at(0.5 * kDuration).inverse(Eigen::Isometry);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 60; ++i) {
    const double z = depth(rng);
    points.push_back(T_wc_middle *
                     (z * Eigen::Vector3d((u(rng) - kCamera.cx) / kCamera.fx, (v(rng) - kCamera.cy) / kCamera.fy, 1.0)));
  }
  for (int step = 0; step * 0.0005 < kDuration; ++step) {
    const double t = step * 0.0005;
    const Eigen::Isometry3d T_cw = camera_at(t);
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d x = T_cw * p;
      const long px = std::lround(kCamera.fx * x.x() / x.z() + kCamera.cx);
      const long py = std::lround(kCamera.fy * x.y() / x.z() + kCamera.cy);
      if (px >= 0 && py >= 0 && px < long(kCamera.width) && py < long(kCamera.height))
        events.push_back(t, uint16_t(px), uint16_t(py), 1);
    }
  }
  return events;
}

RollSweepSettings settings(double max_rate_deg) {
  RollSweepSettings s;
  s.sweep.depth_min = 1.5;
  s.sweep.depth_max = 8.0;
  s.sweep.planes = 64;
  s.max_rate = max_rate_deg * M_PI / 180.0;
  s.evaluations = 24;
  return s;
}

TEST(RollSweep, RolledTurnsEachKnotAboutItsOpticalAxisByItsTime) {
  KnotTrajectory knots;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.3);
  for (int k = 0; k < 6; ++k) {
    host::Vector6d xi;
    for (int i = 0; i < 6; ++i) xi[i] = n(rng);
    knots.add_knot(0.05 * k, host::se3_exp(xi));
  }
  const double rate = 0.7;
  const KnotTrajectory out = rolled(knots, 1, 3, rate);
  ASSERT_EQ(out.size(), knots.size());
  EXPECT_TRUE(out.knot(0).matrix() == knots.knot(0).matrix());  // before the window: untouched
  for (size_t j = 1; j < knots.size(); ++j) {
    const double expected = rate * (std::min(knots.time(j), knots.time(3)) - knots.time(1));
    const host::Vector6d change = host::se3_log(out.knot(j) * knots.knot(j).inverse(Eigen::Isometry));
    host::Vector6d roll = host::Vector6d::Zero();
    roll[5] = expected;
    EXPECT_LT((change - roll).norm(), 1e-12) << "knot " << j << ": " << change.transpose();
    EXPECT_EQ(out.time(j), knots.time(j));
  }
  EXPECT_THROW(rolled(knots, 3, 1, rate), std::invalid_argument);
  EXPECT_THROW(rolled(knots, 1, 6, rate), std::out_of_range);
}

TEST(RollSweep, FindsTheRollRateTheKnotsMiss) {
  const host::EventStream events = make_events(1);
  const KnotTrajectory truth = true_knots();
  const size_t last_knot = truth.size() - 1;
  // Knots that keep the step and miss the roll (the drift tracking leaves): rolled back by the
  // true rate, so the rate that restores them is +kTrueRollRate.
  const KnotTrajectory drifted = rolled(truth, 0, last_knot, -kTrueRollRate);
  const auto found = sweep_roll_rate(events, 0, events.size(), kCamera, drifted, 0, last_knot, 0.5 * kDuration,
                                     settings(30.0));
  EXPECT_EQ(found.evaluations, 24u);
  EXPECT_GT(found.focus, 1.2 * found.focus_before);
  // The search's resolution is 60 * 0.618^22 degrees/s; what limits it is the events' rounding to
  // pixels and the knots' geodesic segments (measured: 12.15 here, 0.47 at the truth below).
  EXPECT_NEAR(found.rate * 180.0 / M_PI, 12.0, 1.0) << "focus " << found.focus_before << " -> " << found.focus;
}

TEST(RollSweep, LeavesKnotsThatFocusBestNearlyWhereTheyAre) {
  const host::EventStream events = make_events(2);
  const KnotTrajectory truth = true_knots();
  const auto found = sweep_roll_rate(events, 0, events.size(), kCamera, truth, 0, truth.size() - 1, 0.5 * kDuration,
                                     settings(30.0));
  EXPECT_NEAR(found.rate * 180.0 / M_PI, 0.0, 1.0);
}

TEST(RollSweep, AZeroBracketOnlyMeasuresAndBadSettingsThrow) {
  const host::EventStream events = make_events(3);
  const KnotTrajectory truth = true_knots();
  const auto still = sweep_roll_rate(events, 0, events.size(), kCamera, truth, 0, truth.size() - 1, 0.25,
                                     settings(0.0));
  EXPECT_EQ(still.rate, 0.0);
  EXPECT_EQ(still.evaluations, 1u);
  EXPECT_EQ(still.focus, still.focus_before);
  RollSweepSettings bad = settings(10.0);
  bad.evaluations = 2;
  EXPECT_THROW(sweep_roll_rate(events, 0, events.size(), kCamera, truth, 0, 2, 0.25, bad), std::invalid_argument);
  bad = settings(-1.0);
  EXPECT_THROW(sweep_roll_rate(events, 0, events.size(), kCamera, truth, 0, 2, 0.25, bad), std::invalid_argument);
  bad.max_rate = NAN;
  EXPECT_THROW(sweep_roll_rate(events, 0, events.size(), kCamera, truth, 0, 2, 0.25, bad), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
