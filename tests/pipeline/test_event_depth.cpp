// The space sweep (EMVS) that gives the first view's depth from events at known poses: points at
// known depths, seen by a camera that steps sideways, fire events along their image tracks; the
// sweep must find their depths, and must keep nothing when the camera only rotates. And the
// Nelder-Mead search the motion sweep (host/pipeline/sweep_motion.hpp) runs; the motion sweep
// itself is tested on the simulated room (tests/tools/test_cli_run.cpp), where its events are
// those of real edges.

#include "host/pipeline/event_depth.hpp"

#include "host/geometry/se3.hpp"
#include "host/pipeline/sweep_motion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace e2egs::testing {
namespace {

using host::pipeline::event_depth;
using host::pipeline::EventDepthResult;
using host::pipeline::EventDepthSettings;
using host::pipeline::nelder_mead;

const host::PinholeCamera kCamera{100.0f, 100.0f, 47.5f, 35.5f, 96, 72};

struct Scene {
  std::vector<Eigen::Vector3d> points;  // in the first camera's frame (the world)
  host::EventStream events;
};

// Camera at time t in [0, 0.1] s: world-to-camera, a step of `baseline` along x (and a little y)
// with a rotation of `rotation_deg` about y.
Eigen::Isometry3d camera_at(double t, double baseline, double rotation_deg) {
  const double s = t / 0.1;
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = Eigen::AngleAxisd(s * rotation_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_wc.translation() = Eigen::Vector3d(s * baseline, 0.2 * s * baseline, 0.0);
  return T_wc.inverse(Eigen::Isometry);
}

// Points at depths 2-5 m spread over the first view, each firing an event wherever it is every
// 0.5 ms, plus uniform noise events (a tenth as many).
Scene make_scene(double baseline, double rotation_deg, uint64_t seed) {
  Scene scene;
  scene.events.sensor = {kCamera.width, kCamera.height};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(8.0, kCamera.width - 24.0), v(8.0, kCamera.height - 8.0), depth(2.0, 5.0);
  for (int i = 0; i < 40; ++i) {
    const double z = depth(rng);
    scene.points.push_back(z * Eigen::Vector3d((u(rng) - kCamera.cx) / kCamera.fx, (v(rng) - kCamera.cy) / kCamera.fy, 1.0));
  }
  std::uniform_int_distribution<int> noise_x(0, kCamera.width - 1), noise_y(0, kCamera.height - 1);
  std::uniform_int_distribution<int> noise_every(0, 49);
  for (int step = 0; step <= 1000; ++step) {
    const double t = step * 0.0001;
    const Eigen::Isometry3d T_cw = camera_at(t, baseline, rotation_deg);
    for (size_t i = 0; i < scene.points.size(); ++i) {
      const Eigen::Vector3d x = T_cw * scene.points[i];
      const long px = std::lround(kCamera.fx * x.x() / x.z() + kCamera.cx), py = std::lround(kCamera.fy * x.y() / x.z() + kCamera.cy);
      if (step % 5 == 0 && px >= 0 && py >= 0 && px < long(kCamera.width) && py < long(kCamera.height))
        scene.events.push_back(t, uint16_t(px), uint16_t(py), 1);
      if (noise_every(rng) == 0) scene.events.push_back(t, uint16_t(noise_x(rng)), uint16_t(noise_y(rng)), -1);
    }
  }
  return scene;
}

EventDepthResult sweep(const Scene& scene, double baseline, double rotation_deg, EventDepthSettings settings = {}) {
  settings.depth_min = 1.5;
  settings.depth_max = 8.0;
  settings.planes = 96;
  return event_depth(scene.events, 0, scene.events.size(), kCamera,
                     [&](double t) { return camera_at(t, baseline, rotation_deg); }, Eigen::Isometry3d::Identity(),
                     settings);
}

TEST(EventDepth, FindsTheDepthOfPointsSeenWithParallax) {
  const double baseline = 0.3, rotation = 2.0;
  const Scene scene = make_scene(baseline, rotation, 3);
  const EventDepthResult r = sweep(scene, baseline, rotation);
  EXPECT_GT(r.events_used, scene.events.size() * 9 / 10);
  // Each point's pixel in the first view (where its ray starts) carries its depth, to within one
  // pixel of disparity over the whole baseline: the events sit at whole pixels (0.5 px of rounding
  // in up to 15 px of disparity), the planes are far finer (0.6% of inverse depth apart at 3 m).
  // Allowed: a tenth of outliers, where two random points' tracks cross or the median filter
  // mixes two points a pixel apart.
  const double one_pixel = 1.0 / (kCamera.fx * baseline);  // in inverse depth
  std::vector<double> errors;
  size_t found = 0, within = 0;
  for (const Eigen::Vector3d& X : scene.points) {
    const long px = std::lround(kCamera.fx * X.x() / X.z() + kCamera.cx), py = std::lround(kCamera.fy * X.y() / X.z() + kCamera.cy);
    const float d = r.depth.depth[size_t(py) * kCamera.width + size_t(px)];
    if (d <= 0) continue;
    ++found;
    within += std::abs(1.0 / d - 1.0 / X.z()) <= one_pixel;
    errors.push_back(std::abs(d / X.z() - 1.0));
  }
  EXPECT_GE(found, scene.points.size() * 8 / 10);
  EXPECT_GE(within * 10, found * 9) << within << " of " << found << " within one pixel of disparity";
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.06) << "median relative depth error (one pixel is 8-17% here)";
  // Kept pixels lie mostly at the points (within 3 px: a track's smear at the planes next to the
  // true one); the rest (about 1 in 6 here) where tracks of several points cross.
  size_t near_a_point = 0;
  for (uint32_t y = 0; y < kCamera.height; ++y)
    for (uint32_t x = 0; x < kCamera.width; ++x) {
      if (r.depth.depth[size_t(y) * kCamera.width + x] <= 0) continue;
      for (const Eigen::Vector3d& X : scene.points)
        if (std::hypot(kCamera.fx * X.x() / X.z() + kCamera.cx - x, kCamera.fy * X.y() / X.z() + kCamera.cy - y) <= 3.0) {
          ++near_a_point;
          break;
        }
    }
  EXPECT_GE(near_a_point * 5, r.pixels_kept * 4) << near_a_point << " of " << r.pixels_kept;
  for (float d : r.depth.depth) EXPECT_TRUE(d == 0.0f || (d >= 1.5f && d <= 8.0f)) << d;
  // Without the depth map (what a motion search asks for): the same votes and focus, no depth.
  EventDepthSettings focus_only;
  focus_only.depth_map = false;
  const EventDepthResult f = sweep(scene, baseline, rotation, focus_only);
  EXPECT_EQ(f.focus, r.focus);
  EXPECT_EQ(f.votes, r.votes);
  EXPECT_TRUE(f.depth.depth.empty());
  EXPECT_EQ(f.pixels_kept, 0u);
  EXPECT_GT(r.focus, sweep(scene, 0.0, rotation).focus) << "the right poses focus the rays better than a pan";
}

// The planes are shared out among threads; each plane's votes arrive in event order whatever the
// count, so the sweep is the same to the bit on 1, 2, 3 or 8 threads (and more than the planes).
// Every event repeated 12 times makes more rays than one block holds (65536), and each is
// counted once.
TEST(EventDepth, TheSameOnAnyNumberOfThreads) {
  const double baseline = 0.3, rotation = 2.0;
  const Scene once = make_scene(baseline, rotation, 3);
  Scene scene;
  scene.events.sensor = once.events.sensor;
  for (size_t i = 0; i < once.events.size(); ++i)
    for (int k = 0; k < 12; ++k)
      scene.events.push_back(once.events.t[i], once.events.x[i], once.events.y[i], once.events.p[i]);
  ASSERT_GT(scene.events.size(), size_t{1} << 16);
  EventDepthSettings one;
  one.threads = 1;
  const EventDepthResult reference = sweep(scene, baseline, rotation, one);
  ASSERT_GT(reference.pixels_kept, 0u);
  EXPECT_EQ(reference.events_used, 12 * sweep(once, baseline, rotation, one).events_used);
  for (uint32_t threads : {2u, 3u, 8u, 200u}) {
    EventDepthSettings settings;
    settings.threads = threads;
    const EventDepthResult r = sweep(scene, baseline, rotation, settings);
    EXPECT_EQ(r.focus, reference.focus) << threads << " threads";
    EXPECT_EQ(r.votes, reference.votes) << threads << " threads";
    EXPECT_EQ(r.depth.depth, reference.depth.depth) << threads << " threads";
    EXPECT_EQ(r.events_used, reference.events_used) << threads << " threads";
    EXPECT_EQ(r.pixels_kept, reference.pixels_kept) << threads << " threads";
  }
}

TEST(EventDepth, FillLendsTheKeptDepthsToTheirNeighbours) {
  const double baseline = 0.3, rotation = 2.0;
  const Scene scene = make_scene(baseline, rotation, 3);
  const EventDepthResult plain = sweep(scene, baseline, rotation);
  EventDepthSettings settings;
  settings.fill_radius = 2;
  const EventDepthResult filled = sweep(scene, baseline, rotation, settings);
  ASSERT_GT(plain.pixels_kept, 0u);
  EXPECT_EQ(filled.pixels_kept, plain.pixels_kept);
  EXPECT_EQ(plain.pixels_filled, 0u);
  EXPECT_GT(filled.pixels_filled, filled.pixels_kept) << "a 5x5 box around each kept pixel";
  const uint32_t W = kCamera.width, H = kCamera.height;
  size_t kept = 0, lent = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      if (plain.depth.depth[p] > 0) {  // kept: untouched by the fill
        EXPECT_EQ(filled.depth.depth[p], plain.depth.depth[p]);
        ++kept;
        continue;
      }
      // Not kept: a depth exactly when a kept pixel is within the box, the median of theirs.
      std::vector<float> near;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int xx = int(x) + dx, yy = int(y) + dy;
          if (xx < 0 || yy < 0 || xx >= int(W) || yy >= int(H)) continue;
          if (const float d = plain.depth.depth[size_t(yy) * W + xx]; d > 0) near.push_back(d);
        }
      if (near.empty()) {
        EXPECT_EQ(filled.depth.depth[p], 0.0f) << x << "," << y;
      } else {
        std::sort(near.begin(), near.end());
        EXPECT_EQ(filled.depth.depth[p], near[near.size() / 2]) << x << "," << y;
        ++lent;
      }
    }
  EXPECT_EQ(kept, filled.pixels_kept);
  EXPECT_EQ(lent, filled.pixels_filled);
}

TEST(EventDepth, KeepsNothingUnderAPureRotation) {
  const Scene scene = make_scene(0.0, 4.0, 5);
  const EventDepthResult r = sweep(scene, 0.0, 4.0);
  EXPECT_GT(r.events_used, 0u);
  EXPECT_EQ(r.pixels_kept, 0u) << "every depth explains a rotation equally";
}

TEST(EventDepth, NoEventsGiveNoDepth) {
  const Scene scene = make_scene(0.3, 0.0, 7);
  const EventDepthResult r = sweep(scene, 0.3, 0.0, {});
  const EventDepthResult empty = event_depth(scene.events, 10, 10, kCamera, [](double) { return Eigen::Isometry3d::Identity(); },
                                             Eigen::Isometry3d::Identity(), {});
  EXPECT_GT(r.pixels_kept, 0u);
  EXPECT_EQ(empty.events_used, 0u);
  EXPECT_EQ(empty.pixels_kept, 0u);
  for (float d : empty.depth.depth) EXPECT_EQ(d, 0.0f);
}

TEST(EventDepth, RejectsBadSettings) {
  const host::EventStream none;
  auto identity = [](double) { return Eigen::Isometry3d::Identity(); };
  EventDepthSettings one_plane;
  one_plane.planes = 1;
  EventDepthSettings inverted;
  inverted.depth_min = 3.0, inverted.depth_max = 2.0;
  EXPECT_THROW(event_depth(none, 0, 0, kCamera, identity, Eigen::Isometry3d::Identity(), one_plane), std::invalid_argument);
  EXPECT_THROW(event_depth(none, 0, 0, kCamera, identity, Eigen::Isometry3d::Identity(), inverted), std::invalid_argument);
  EXPECT_THROW(event_depth(none, 0, 0, host::PinholeCamera{}, identity, Eigen::Isometry3d::Identity(), {}),
               std::invalid_argument);
}

TEST(NelderMead, MinimisesTheRosenbrockValley) {
  auto rosenbrock = [](const Eigen::VectorXd& x) {
    return 100.0 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1.0 - x[0], 2);
  };
  double value = 0.0;
  uint32_t calls = 0;
  const Eigen::VectorXd x = nelder_mead(rosenbrock, Eigen::Vector2d(-1.2, 1.0), Eigen::Vector2d(0.5, 0.5), 2000, &value, &calls);
  EXPECT_NEAR(x[0], 1.0, 1e-3);
  EXPECT_NEAR(x[1], 1.0, 2e-3);
  EXPECT_LT(value, 1e-6);
  EXPECT_LE(calls, 2000u);
  // A non-finite value counts as worse than any finite one.
  auto walled = [](const Eigen::VectorXd& p) { return p[0] < 0 ? NAN : (p[0] - 2) * (p[0] - 2); };
  EXPECT_NEAR(nelder_mead(walled, Eigen::VectorXd::Constant(1, 0.5), Eigen::VectorXd::Constant(1, 1.0), 200)[0], 2.0, 1e-3);
}

}  // namespace
}  // namespace e2egs::testing
