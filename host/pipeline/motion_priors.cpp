#include "host/pipeline/motion_priors.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace e2egs::host::pipeline {

Vector6d motion_prior_precision(double weight, double sigma_translation, double sigma_rotation_deg) {
  if (!(weight >= 0 && sigma_translation > 0 && sigma_rotation_deg > 0 && std::isfinite(weight)))
    throw std::invalid_argument(fmt::format("motion prior: weight {}, sigmas {} and {} degrees", weight,
                                            sigma_translation, sigma_rotation_deg));
  const double sr = sigma_rotation_deg * M_PI / 180.0;
  Vector6d precision;
  precision << Eigen::Vector3d::Constant(weight / (sigma_translation * sigma_translation)),
      Eigen::Vector3d::Constant(weight / (sr * sr));
  return precision;
}

std::vector<TrainingStepSettings::PosePrior> smoothness_priors(const KnotTrajectory& trajectory, size_t first_knot,
                                                               size_t last_knot, const Vector6d& precision) {
  std::vector<TrainingStepSettings::PosePrior> priors;
  for (size_t k = std::max<size_t>(1, first_knot); k <= last_knot && k + 1 < trajectory.size(); ++k) {
    const double tau =
        (trajectory.time(k) - trajectory.time(k - 1)) / (trajectory.time(k + 1) - trajectory.time(k - 1));
    priors.push_back({k, segment_pose(trajectory.knot(k - 1), trajectory.knot(k + 1), tau), precision});
  }
  return priors;
}

}  // namespace e2egs::host::pipeline
