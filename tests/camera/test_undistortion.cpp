#include "host/camera/undistortion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tests/camera/camera_fixtures.hpp"

namespace e2egs::testing {
namespace {

using host::CameraModel;
using host::PinholeIntrinsics;


TEST(UndistortionMap, MatchesDirectComputationAtEveryPixel) {
  const CameraModel camera = davis240c();
  const PinholeIntrinsics target = camera.intrinsics();  // same K, distortion removed
  const host::UndistortionMap map = host::build_undistortion_map(camera, target);
  ASSERT_EQ(map.sensor, (host::SensorSize{240, 180}));
  ASSERT_EQ(map.x.size(), 240u * 180u);
  size_t valid = 0;
  double worst_reprojection = 0.0;
  for (uint32_t r = 0; r < 180; ++r) {
    for (uint32_t c = 0; c < 240; ++c) {
      const auto ray = camera.unproject(Eigen::Vector2d(c, r));
      ASSERT_TRUE(ray.has_value());
      const Eigen::Vector2d direct = target.to_pixel(ray->head<2>());
      const bool inside = std::floor(direct.x() + 0.5) >= 0 && std::floor(direct.x() + 0.5) < 240 &&
                          std::floor(direct.y() + 0.5) >= 0 && std::floor(direct.y() + 0.5) < 180;
      ASSERT_EQ(map.valid(c, r), inside) << c << "," << r << " -> " << direct.transpose();
      EXPECT_EQ(std::isnan(map.y[map.index(c, r)]), !inside);
      if (!inside) continue;
      ++valid;
      EXPECT_NEAR(map.x[map.index(c, r)], direct.x(), 1e-4);  // float storage
      EXPECT_NEAR(map.y[map.index(c, r)], direct.y(), 1e-4);
      // Independent of unproject: the rectified position projects back onto the sensor pixel.
      const Eigen::Vector2d n = target.to_normalised(Eigen::Vector2d(map.x[map.index(c, r)], map.y[map.index(c, r)]));
      const auto back = camera.project(Eigen::Vector3d(n.x(), n.y(), 1.0));
      ASSERT_TRUE(back.has_value());
      worst_reprojection = std::max(worst_reprojection, (*back - Eigen::Vector2d(c, r)).norm());
    }
  }
  EXPECT_LT(worst_reprojection, 1e-3);
  EXPECT_EQ(map.valid_count(), valid);
  // Barrel distortion: the sensor's corners rectify outside an image of the same size, the
  // principal point onto itself.
  EXPECT_FALSE(map.valid(0, 0));
  EXPECT_FALSE(map.valid(239, 179));
  EXPECT_TRUE(map.valid(132, 110));
  EXPECT_NEAR(map.x[map.index(132, 110)], 132.0f, 1e-6);
  EXPECT_LT(valid, 240u * 180u);
  EXPECT_GT(valid, 240u * 180u * 7 / 10);
}

TEST(UndistortionMap, AWiderTargetKeepsEveryPixel) {
  const CameraModel camera = davis240c();
  const PinholeIntrinsics wide{150.0, 150.0, 160.0, 120.0, 320, 240};
  const host::UndistortionMap map = host::build_undistortion_map(camera, wide);
  EXPECT_EQ(map.valid_count(), 240u * 180u);
  EXPECT_EQ(map.target.width, 320u);
}

TEST(UndistortionMap, EventsMoveToTheirNearestRectifiedPixelInOrder) {
  const CameraModel camera = davis240c();
  const host::UndistortionMap map = host::build_undistortion_map(camera, camera.intrinsics());
  host::EventStream events;
  events.sensor = {240, 180};
  events.push_back(0.1, 132, 110, 1);   // principal point: stays
  events.push_back(0.2, 0, 0, -1);      // corner: outside, dropped
  events.push_back(0.2, 200, 40, -1);   // moves outward
  events.push_back(0.3, 239, 179, 1);   // corner: dropped
  events.push_back(0.4, 100, 100, 1);
  const host::EventStream original = events;

  const size_t dropped = host::undistort_events(events, map);
  EXPECT_EQ(dropped, 2u);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events.sensor, (host::SensorSize{240, 180}));
  const size_t kept[] = {0, 2, 4};
  for (size_t k = 0; k < 3; ++k) {
    const size_t i = kept[k];
    EXPECT_EQ(events.t[k], original.t[i]);
    EXPECT_EQ(events.p[k], original.p[i]);
    const size_t m = map.index(original.x[i], original.y[i]);
    EXPECT_EQ(events.x[k], static_cast<uint16_t>(std::lround(map.x[m])));
    EXPECT_EQ(events.y[k], static_cast<uint16_t>(std::lround(map.y[m])));
  }
  EXPECT_EQ(events.x[0], 132);
  EXPECT_EQ(events.y[0], 110);
  EXPECT_GT(events.x[1], 200);  // barrel distortion undone: away from the centre
  EXPECT_LT(events.y[1], 40);

  host::EventStream wrong;
  wrong.sensor = {346, 260};
  EXPECT_THROW(host::undistort_events(wrong, map), std::invalid_argument);
}

TEST(UndistortionMap, TargetSizeBecomesTheStreamsSensor) {
  const CameraModel camera = davis240c();
  const host::UndistortionMap map = host::build_undistortion_map(camera, {150.0, 150.0, 160.0, 120.0, 320, 240});
  host::EventStream events;
  events.sensor = {240, 180};
  for (uint16_t x = 0; x < 240; x += 7) events.push_back(0.001 * x, x, 90, 1);
  EXPECT_EQ(host::undistort_events(events, map), 0u);
  EXPECT_EQ(events.sensor, (host::SensorSize{320, 240}));
  for (size_t i = 1; i < events.size(); ++i) {
    EXPECT_GT(events.x[i], events.x[i - 1]);  // a row stays in order left to right
    EXPECT_LT(events.x[i], 320);
  }
}

}  // namespace
}  // namespace e2egs::testing
