#include "host/camera/camera_model.hpp"

#include <Eigen/LU>
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace e2egs::host {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Undistortion stops when |distort(x) - target| is below this (normalised units: ~1e-9 px at
// f = 1000) and gives up after this many iterations.
constexpr double kUndistortTolerance = 1e-12;
constexpr int kMaxIterations = 100;

// First zero of f on (0, limit], scanning with steps of `step` * max(1, s) and then bisecting; the
// limit when f stays positive. f(0) = 1 for both radial profiles below.
template <typename F>
double first_zero(F f, double limit, double step) {
  double lo = 0.0;
  while (lo < limit) {
    const double hi = std::min(limit, lo + step * std::max(1.0, lo));
    if (f(hi) <= 0.0) {
      double a = lo, b = hi;
      for (int i = 0; i < 200 && b - a > 1e-15 * b; ++i) {
        const double m = 0.5 * (a + b);
        (f(m) > 0.0 ? a : b) = m;
      }
      return a;  // the last point where the profile still increases
    }
    lo = hi;
  }
  return limit;
}

// theta_d(theta) of the equidistant model and its derivative.
double kb_theta_d(const std::array<double, 5>& k, double theta) {
  const double t2 = theta * theta;
  return theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
}

double kb_theta_d_derivative(const std::array<double, 5>& k, double theta) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
}

}  // namespace

size_t coefficient_count(DistortionModel model) {
  switch (model) {
    case DistortionModel::None: return 0;
    case DistortionModel::RadTan: return 5;
    case DistortionModel::Equidistant: return 4;
  }
  return 0;
}

const char* model_name(DistortionModel model) {
  switch (model) {
    case DistortionModel::None: return "none";
    case DistortionModel::RadTan: return "radtan";
    case DistortionModel::Equidistant: return "equidistant";
  }
  return "?";
}

CameraModel::CameraModel(const PinholeIntrinsics& intrinsics, DistortionModel model,
                         std::span<const double> coefficients)
    : intrinsics_(intrinsics), model_(model) {
  const PinholeIntrinsics& in = intrinsics;
  if (!(std::isfinite(in.fx) && in.fx > 0.0 && std::isfinite(in.fy) && in.fy > 0.0))
    throw std::invalid_argument(fmt::format("focal lengths fx={} fy={} must be positive", in.fx, in.fy));
  if (!std::isfinite(in.cx) || !std::isfinite(in.cy))
    throw std::invalid_argument(fmt::format("principal point cx={} cy={} must be finite", in.cx, in.cy));
  if (in.width == 0 || in.height == 0)
    throw std::invalid_argument(fmt::format("image size {}x{} must be positive", in.width, in.height));
  if (coefficients.size() != coefficient_count(model))
    throw std::invalid_argument(fmt::format("the {} model takes {} coefficients, got {}", model_name(model),
                                            coefficient_count(model), coefficients.size()));
  for (size_t i = 0; i < coefficients.size(); ++i) {
    if (!std::isfinite(coefficients[i]))
      throw std::invalid_argument(fmt::format("distortion coefficient {} is not finite", i));
    coefficients_[i] = coefficients[i];
  }

  const auto& k = coefficients_;
  switch (model_) {
    case DistortionModel::None:
      valid_radius_ = kInfinity;
      break;
    case DistortionModel::RadTan: {
      // d/dr [r R(r)] = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 with s = r^2 (k = k1 k2 p1 p2 k3).
      auto slope = [&](double s) { return 1.0 + s * (3.0 * k[0] + s * (5.0 * k[1] + s * 7.0 * k[4])); };
      constexpr double kLimit = 1e4;  // s = r^2, r = 100: 89.4 degrees off axis
      const double s = first_zero(slope, kLimit, 1e-3);
      valid_radius_ = s == kLimit ? kInfinity : std::sqrt(s);
      break;
    }
    case DistortionModel::Equidistant: {
      constexpr double kHalfPi = std::numbers::pi / 2.0;
      valid_theta_ = first_zero([&](double t) { return kb_theta_d_derivative(k, t); }, kHalfPi, 1e-4);
      valid_radius_ = valid_theta_ == kHalfPi ? kInfinity : std::tan(valid_theta_);
      break;
    }
  }
}

CameraModel CameraModel::pinhole(const PinholeIntrinsics& intrinsics) {
  return CameraModel(intrinsics, DistortionModel::None, {});
}

CameraModel CameraModel::radtan(const PinholeIntrinsics& intrinsics, double k1, double k2, double p1, double p2,
                                double k3) {
  const double c[5] = {k1, k2, p1, p2, k3};
  return CameraModel(intrinsics, DistortionModel::RadTan, c);
}

CameraModel CameraModel::equidistant(const PinholeIntrinsics& intrinsics, double k1, double k2, double k3, double k4) {
  const double c[4] = {k1, k2, k3, k4};
  return CameraModel(intrinsics, DistortionModel::Equidistant, c);
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& p) const {
  const auto& k = coefficients_;
  switch (model_) {
    case DistortionModel::None:
      return p;
    case DistortionModel::RadTan: {
      const double x = p.x(), y = p.y();
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      return {x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
              y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y};
    }
    case DistortionModel::Equidistant: {
      const double r = p.norm();
      if (r < 1e-10) return p;  // theta_d / r = 1 + O(r^2)
      return (kb_theta_d(k, std::atan(r)) / r) * p;
    }
  }
  return p;
}

std::optional<Eigen::Vector2d> CameraModel::undistort(const Eigen::Vector2d& target) const {
  const auto& k = coefficients_;
  switch (model_) {
    case DistortionModel::None:
      return target;

    case DistortionModel::RadTan: {
      // Damped Newton on F(p) = distort(p) - target, started at the target; a step is halved
      // until it lowers |F| and stays inside the valid radius, so it cannot jump over the fold.
      Eigen::Vector2d p = target;
      if (p.norm() > valid_radius_) p *= 0.5 * valid_radius_ / p.norm();  // start inside the valid region
      Eigen::Vector2d residual = distort(p) - target;
      for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
        if (residual.norm() < kUndistortTolerance) break;
        const double x = p.x(), y = p.y();
        const double r2 = x * x + y * y;
        const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
        const double dradial = k[0] + r2 * (2.0 * k[1] + r2 * 3.0 * k[4]);  // dR/d(r2)
        Eigen::Matrix2d J;
        J(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * k[2] * y + 6.0 * k[3] * x;
        J(0, 1) = 2.0 * x * y * dradial + 2.0 * k[2] * x + 2.0 * k[3] * y;
        J(1, 0) = J(0, 1);
        J(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * k[2] * y + 2.0 * k[3] * x;
        if (!(std::abs(J.determinant()) > 1e-12)) return std::nullopt;
        Eigen::Vector2d step = J.inverse() * residual;
        bool improved = false;
        for (int halving = 0; halving < 40 && !improved; ++halving, step *= 0.5) {
          const Eigen::Vector2d candidate = p - step;
          if (candidate.norm() > valid_radius_) continue;
          const Eigen::Vector2d candidate_residual = distort(candidate) - target;
          if (candidate_residual.norm() < residual.norm()) {
            p = candidate;
            residual = candidate_residual;
            improved = true;
          }
        }
        if (!improved) break;
      }
      if (!(residual.norm() < kUndistortTolerance) || p.norm() > valid_radius_) return std::nullopt;
      return p;
    }

    case DistortionModel::Equidistant: {
      // theta_d(theta) is increasing on [0, valid_theta_): safeguarded Newton within a bracket.
      const double rd = target.norm();
      if (rd < 1e-10) return target;
      double lo = 0.0, hi = valid_theta_;
      if (rd > kb_theta_d(k, hi)) return std::nullopt;  // outside the image of the valid region
      double theta = std::min(rd, 0.5 * (lo + hi));
      bool converged = false;
      for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
        const double f = kb_theta_d(k, theta) - rd;
        if (std::abs(f) < kUndistortTolerance) {
          converged = true;
          break;
        }
        (f > 0.0 ? hi : lo) = theta;
        double next = theta - f / kb_theta_d_derivative(k, theta);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket: bisect
        theta = next;
      }
      if (!converged || theta >= std::numbers::pi / 2.0) return std::nullopt;
      return (std::tan(theta) / rd) * target;
    }
  }
  return std::nullopt;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p_camera) const {
  if (!(p_camera.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d normalised = p_camera.head<2>() / p_camera.z();
  if (!(normalised.norm() <= valid_radius_)) return std::nullopt;
  return intrinsics_.to_pixel(distort(normalised));
}

std::optional<Eigen::Vector3d> CameraModel::unproject(const Eigen::Vector2d& pixel) const {
  const std::optional<Eigen::Vector2d> normalised = undistort(intrinsics_.to_normalised(pixel));
  if (!normalised) return std::nullopt;
  return Eigen::Vector3d(normalised->x(), normalised->y(), 1.0);
}

}  // namespace e2egs::host
