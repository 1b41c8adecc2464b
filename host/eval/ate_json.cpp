#include "host/eval/ate_json.hpp"

namespace e2egs::host {

double ate_percent_of_length(const AteResult& ate) {
  return ate.matched_groundtruth_length > 0 ? 100.0 * ate.rmse / ate.matched_groundtruth_length : 0.0;
}

nlohmann::json ate_summary_json(const AteResult& ate) {
  return {{"alignment", std::string(alignment_name(ate.alignment))},
          {"matched", ate.matched},
          {"rmse", ate.rmse},
          {"mean", ate.mean},
          {"median", ate.median},
          {"max", ate.max},
          {"min", ate.min},
          {"std", ate.stddev},
          {"rotation_rmse_deg", ate.rotation_rmse_deg},
          {"rotation_mean_deg", ate.rotation_mean_deg},
          {"rotation_median_deg", ate.rotation_median_deg},
          {"rotation_max_deg", ate.rotation_max_deg},
          {"orientation_rmse_deg", ate.orientation_rmse_deg},
          {"orientation_max_deg", ate.orientation_max_deg},
          {"scale", ate.scale},
          {"groundtruth_length", ate.groundtruth_length},
          {"matched_groundtruth_length", ate.matched_groundtruth_length},
          {"rmse_percent_of_length", ate_percent_of_length(ate)}};
}

}  // namespace e2egs::host
