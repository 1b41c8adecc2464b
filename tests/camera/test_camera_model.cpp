#include "host/camera/camera_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "tests/camera/camera_fixtures.hpp"

namespace e2egs::testing {
namespace {

using host::CameraModel;
using host::PinholeIntrinsics;

CameraModel tumvie_like() { return tum_vie_kb4(); }

// Largest reprojection error over every pixel centre of the image: pixel -> ray -> pixel.
double worst_pixel_round_trip(const CameraModel& camera, size_t& failures) {
  double worst = 0.0;
  failures = 0;
  for (uint32_t v = 0; v < camera.intrinsics().height; ++v) {
    for (uint32_t u = 0; u < camera.intrinsics().width; ++u) {
      const Eigen::Vector2d pixel(u, v);
      const auto ray = camera.unproject(pixel);
      if (!ray) {
        ++failures;
        continue;
      }
      const auto back = camera.project(*ray * 3.7);  // any depth along the ray
      if (!back) {
        ++failures;
        continue;
      }
      worst = std::max(worst, (*back - pixel).norm());
    }
  }
  return worst;
}

TEST(CameraModel, PixelRoundTripOverTheWholeImage) {
  for (const CameraModel& camera : {davis240c(), tumvie_like()}) {
    size_t failures = 0;
    const double worst = worst_pixel_round_trip(camera, failures);
    EXPECT_EQ(failures, 0u) << host::model_name(camera.model());
    EXPECT_LT(worst, 1e-3) << host::model_name(camera.model());
    EXPECT_LT(worst, 1e-8) << host::model_name(camera.model());  // what Newton actually reaches
  }
}

// Undistorted -> distorted -> undistorted, over the undistorted region the image sees (and a
// margin), measured in pixels.
TEST(CameraModel, DistortUndistortRoundTripOverTheWholeImage) {
  for (const CameraModel& camera : {davis240c(), tumvie_like()}) {
    const PinholeIntrinsics& in = camera.intrinsics();
    // The undistorted extent: from the image corner's ray, plus 10 %.
    const Eigen::Vector2d corner = camera.unproject(Eigen::Vector2d(0, 0))->head<2>().cwiseAbs() * 1.1;
    double worst = 0.0;
    for (int i = 0; i <= 200; ++i) {
      for (int j = 0; j <= 200; ++j) {
        const Eigen::Vector2d p(corner.x() * (i / 100.0 - 1.0), corner.y() * (j / 100.0 - 1.0));
        const auto back = camera.undistort(camera.distort(p));
        ASSERT_TRUE(back.has_value()) << p.transpose();
        worst = std::max(worst, std::max(in.fx * std::abs(back->x() - p.x()), in.fy * std::abs(back->y() - p.y())));
      }
    }
    EXPECT_LT(worst, 1e-3) << host::model_name(camera.model());
    // And distorted -> undistorted -> distorted at every pixel's normalised coordinates.
    worst = 0.0;
    for (uint32_t v = 0; v < in.height; v += 3)
      for (uint32_t u = 0; u < in.width; u += 3) {
        const Eigen::Vector2d d = in.to_normalised(Eigen::Vector2d(u, v));
        worst = std::max(worst, in.fx * (camera.distort(*camera.undistort(d)) - d).norm());
      }
    EXPECT_LT(worst, 1e-3) << host::model_name(camera.model());
  }
}

TEST(CameraModel, ProjectAndUnprojectAgreeOnPointsInFront) {
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> u(-0.5, 0.5), depth(0.2, 30.0);
  for (const CameraModel& camera : {davis240c(), tumvie_like()}) {
    for (int i = 0; i < 1000; ++i) {
      const double z = depth(rng);
      const Eigen::Vector3d p(u(rng) * z, u(rng) * z, z);
      const auto pixel = camera.project(p);
      ASSERT_TRUE(pixel.has_value());
      const auto ray = camera.unproject(*pixel);
      ASSERT_TRUE(ray.has_value());
      EXPECT_EQ(ray->z(), 1.0);
      EXPECT_LT((*ray * z - p).norm(), 1e-9 * z);
    }
    EXPECT_FALSE(camera.project(Eigen::Vector3d(0.1, 0.1, 0.0)).has_value());
    EXPECT_FALSE(camera.project(Eigen::Vector3d(0.1, 0.1, -1.0)).has_value());
  }
}

TEST(CameraModel, DistortionFormulasOnSinglePoints) {
  const PinholeIntrinsics in{100.0, 120.0, 50.0, 40.0, 100, 80};
  // Radial only: xd = x (1 + k1 r^2 + k2 r^4 + k3 r^6).
  const CameraModel radial = CameraModel::radtan(in, -0.2, 0.05, 0.0, 0.0, 0.01);
  const double r2 = 0.25;
  EXPECT_NEAR(radial.distort({0.5, 0.0}).x(), 0.5 * (1 - 0.2 * r2 + 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2), 1e-15);
  // Tangential only, OpenCV: xd = x + 2 p1 x y + p2 (r^2 + 2 x^2), yd = y + p1 (r^2 + 2 y^2) + 2 p2 x y.
  const CameraModel tangential = CameraModel::radtan(in, 0.0, 0.0, 0.01, -0.02, 0.0);
  const Eigen::Vector2d d = tangential.distort({0.3, -0.4});
  EXPECT_NEAR(d.x(), 0.3 + 2 * 0.01 * 0.3 * -0.4 - 0.02 * (0.25 + 2 * 0.09), 1e-15);
  EXPECT_NEAR(d.y(), -0.4 + 0.01 * (0.25 + 2 * 0.16) + 2 * -0.02 * 0.3 * -0.4, 1e-15);
  // Equidistant: a ray at angle theta off axis lands at radius theta_d(theta).
  const CameraModel kb = CameraModel::equidistant(in, 0.1, -0.02, 0.003, -0.0004);
  const double theta = 0.6;
  const double t2 = theta * theta;
  const double theta_d = theta * (1 + 0.1 * t2 - 0.02 * t2 * t2 + 0.003 * t2 * t2 * t2 - 0.0004 * t2 * t2 * t2 * t2);
  EXPECT_NEAR(kb.distort({0.0, std::tan(theta)}).y(), theta_d, 1e-15);
  EXPECT_NEAR(kb.distort({1e-12, 0.0}).x(), 1e-12, 1e-27);
  EXPECT_LT((kb.distort({0.0, 0.0})).norm(), 1e-300);
  // Pinhole: u = fx x / z + cx.
  const auto pixel = CameraModel::pinhole(in).project({0.2, -0.1, 2.0});
  EXPECT_NEAR(pixel->x(), 100.0 * 0.1 + 50.0, 1e-12);
  EXPECT_NEAR(pixel->y(), 120.0 * -0.05 + 40.0, 1e-12);
  // Pixel (cx, cy) is the optical axis for every model.
  for (const CameraModel& camera : {radial, tangential, kb, davis240c(), tumvie_like()}) {
    const PinholeIntrinsics& i = camera.intrinsics();
    EXPECT_LT((camera.unproject({i.cx, i.cy})->head<2>()).norm(), 1e-15);
  }
}

TEST(CameraModel, ValidFieldOfViewStopsAtTheFold) {
  const PinholeIntrinsics in{100.0, 100.0, 50.0, 50.0, 100, 100};
  EXPECT_EQ(davis240c().valid_radius(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(tumvie_like().valid_radius(), std::numeric_limits<double>::infinity());
  // rd = r (1 - 0.5 r^2) rises until r = sqrt(2/3), where rd = sqrt(2/3) * 2/3, then falls.
  const CameraModel folding = CameraModel::radtan(in, -0.5, 0.0, 0.0, 0.0, 0.0);
  const double r_max = std::sqrt(2.0 / 3.0);
  EXPECT_NEAR(folding.valid_radius(), r_max, 1e-9);
  const double rd_max = r_max * 2.0 / 3.0;
  const auto inside = folding.undistort({0.99 * rd_max, 0.0});
  ASSERT_TRUE(inside.has_value());
  EXPECT_LT(inside->x(), r_max);  // the root before the fold, not the one after it
  EXPECT_NEAR(folding.distort(*inside).x(), 0.99 * rd_max, 1e-12);
  EXPECT_FALSE(folding.undistort({1.01 * rd_max, 0.0}).has_value());  // no pixel of the valid region
  EXPECT_FALSE(folding.project({0.9, 0.0, 1.0}).has_value());          // beyond the fold
  EXPECT_TRUE(folding.project({0.8, 0.0, 1.0}).has_value());
  // KB4 with theta_d = theta (1 - 0.3 theta^2): rises until theta = 1 / sqrt(0.9).
  const CameraModel kb = CameraModel::equidistant(in, -0.3, 0.0, 0.0, 0.0);
  EXPECT_NEAR(kb.valid_radius(), std::tan(1.0 / std::sqrt(0.9)), 1e-8);
  const double theta_max = 1.0 / std::sqrt(0.9);
  const double theta_d_max = theta_max * (1 - 0.3 * theta_max * theta_max);
  EXPECT_TRUE(kb.undistort({0.0, 0.98 * theta_d_max}).has_value());
  EXPECT_FALSE(kb.undistort({0.0, 1.02 * theta_d_max}).has_value());
}

TEST(CameraModel, RejectsInvalidParameters) {
  const PinholeIntrinsics good{100.0, 100.0, 50.0, 50.0, 100, 100};
  PinholeIntrinsics bad = good;
  bad.fx = 0.0;
  EXPECT_THROW(CameraModel::pinhole(bad), std::invalid_argument);
  bad = good;
  bad.fy = NAN;
  EXPECT_THROW(CameraModel::pinhole(bad), std::invalid_argument);
  bad = good;
  bad.width = 0;
  EXPECT_THROW(CameraModel::pinhole(bad), std::invalid_argument);
  const double three[3] = {0.1, 0.2, 0.3};
  EXPECT_THROW(CameraModel(good, host::DistortionModel::Equidistant, three), std::invalid_argument);
  EXPECT_THROW(CameraModel::radtan(good, 0.1, NAN, 0.0, 0.0), std::invalid_argument);
  const CameraModel kb = CameraModel::equidistant(good, 0.1, 0.2, 0.3, 0.4);
  ASSERT_EQ(kb.coefficients().size(), 4u);
  EXPECT_EQ(kb.coefficients()[3], 0.4);
  EXPECT_EQ(davis240c().coefficients().size(), 5u);
  EXPECT_EQ(davis240c().coefficients()[2], -0.0003);
}

}  // namespace
}  // namespace e2egs::testing
