#pragma once
// Camera models: pinhole intrinsics plus lens distortion, in double precision.
//
// Conventions (OpenCV): camera axes x right, y down, z forward; pixel (u, v) = (column, row) with
// integer coordinates at pixel centres, so pixel (0, 0)'s centre is at (0, 0). "Normalised"
// coordinates are (x/z, y/z) on the z = 1 plane; distortion maps undistorted normalised
// coordinates to distorted ones, then u = fx * xd + cx, v = fy * yd + cy.
//
// Distortion models:
//   None         pinhole.
//   RadTan       OpenCV / ECD "plumb bob", coefficients k1 k2 p1 p2 k3:
//                  r2 = x^2 + y^2, R = 1 + k1 r2 + k2 r2^2 + k3 r2^3,
//                  xd = x R + 2 p1 x y + p2 (r2 + 2 x^2),  yd = y R + p1 (r2 + 2 y^2) + 2 p2 x y.
//   Equidistant  Kannala-Brandt, Basalt/TUM-VIE "kb4" and OpenCV fisheye, coefficients k1..k4:
//                  theta = atan(r) (angle off the optical axis), r = |(x, y)|,
//                  theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//                  (xd, yd) = (theta_d / r) (x, y).
//
// Valid field of view: a polynomial distortion is one-to-one only out to the first radius where
// its radial profile stops increasing (d rd / d r = 0, RadTan; d theta_d / d theta = 0, KB4);
// beyond it the image folds back on itself and undistortion has spurious solutions. That radius
// is found once per model (valid_radius(), in normalised units, i.e. tan of the half angle;
// +infinity when the profile keeps increasing, searched out to r = 100 for RadTan). KB4 is also
// limited to theta < pi/2 here because rays are returned on the z = 1 plane. project() refuses
// points beyond it and undistort() never returns one. Realistic calibrations are monotonic well
// past their image corners (the ECD DAVIS240C radtan profile increases everywhere).

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace e2egs::host {

struct PinholeIntrinsics {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  uint32_t width = 0;   // pixels
  uint32_t height = 0;

  Eigen::Vector2d to_pixel(const Eigen::Vector2d& normalised) const {
    return {fx * normalised.x() + cx, fy * normalised.y() + cy};
  }
  Eigen::Vector2d to_normalised(const Eigen::Vector2d& pixel) const {
    return {(pixel.x() - cx) / fx, (pixel.y() - cy) / fy};
  }
};

enum class DistortionModel { None, RadTan, Equidistant };

// Number of coefficients a model takes: 0, 5 (k1 k2 p1 p2 k3) or 4 (k1 k2 k3 k4).
size_t coefficient_count(DistortionModel model);
const char* model_name(DistortionModel model);  // "none", "radtan", "equidistant"

class CameraModel {
 public:
  // Throws std::invalid_argument for a non-positive or non-finite focal length, a non-finite
  // principal point or coefficient, a zero image size, or a coefficient count that does not
  // match the model.
  CameraModel(const PinholeIntrinsics& intrinsics, DistortionModel model, std::span<const double> coefficients);

  static CameraModel pinhole(const PinholeIntrinsics& intrinsics);
  static CameraModel radtan(const PinholeIntrinsics& intrinsics, double k1, double k2, double p1, double p2,
                            double k3 = 0.0);
  static CameraModel equidistant(const PinholeIntrinsics& intrinsics, double k1, double k2, double k3, double k4);

  const PinholeIntrinsics& intrinsics() const noexcept { return intrinsics_; }
  DistortionModel model() const noexcept { return model_; }
  std::span<const double> coefficients() const noexcept { return {coefficients_.data(), coefficient_count(model_)}; }

  // Largest undistorted normalised radius of the one-to-one region (see above).
  double valid_radius() const noexcept { return valid_radius_; }

  // Undistorted -> distorted normalised coordinates. Defined everywhere, one-to-one only within
  // valid_radius().
  Eigen::Vector2d distort(const Eigen::Vector2d& undistorted) const;
  // Distorted -> undistorted normalised coordinates by damped Newton iterations, converged when
  // the distortion of the result matches to 1e-12 (~1e-9 px). Empty when the point lies outside
  // the image of the valid region or the iterations do not converge.
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& distorted) const;

  // Pixel of a point in the camera frame; empty for z <= 0 or beyond the valid field of view.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera) const;
  // Ray (x, y, 1) through a pixel; empty where undistort is.
  std::optional<Eigen::Vector3d> unproject(const Eigen::Vector2d& pixel) const;

 private:
  PinholeIntrinsics intrinsics_;
  DistortionModel model_;
  std::array<double, 5> coefficients_{};
  double valid_radius_;
  double valid_theta_ = 0.0;  // Equidistant: the same limit as an angle
};

}  // namespace e2egs::host
