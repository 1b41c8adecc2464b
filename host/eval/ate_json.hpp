#pragma once
// The one JSON form of an ATE summary, written by both `e2egs eval` (with the per-pose errors and
// the alignment around it) and `e2egs run`'s metrics.json (one per alignment), so that a script
// reads the same keys from either.

#include "host/eval/trajectory_metrics.hpp"

#include <nlohmann/json.hpp>

namespace e2egs::host {

// {alignment, matched, rmse, mean, median, max, min, std, scale, groundtruth_length (the whole
// ground truth's path), matched_groundtruth_length, rmse_percent_of_length (of the matched path)}.
nlohmann::json ate_summary_json(const AteResult& ate);

// 100 rmse / matched_groundtruth_length (0 for a path of no length): the summary's
// rmse_percent_of_length, and what the report prints.
double ate_percent_of_length(const AteResult& ate);

}  // namespace e2egs::host
