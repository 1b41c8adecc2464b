#pragma once
// Several `e2egs run` outputs side by side, as the README's seed tables report them: each run's
// metrics.json read back strictly (a missing or mistyped field names the file and the key), one
// row of figures per run, and the mean, median, least and greatest of each figure over the runs.
// A run's outputs differ from seed to seed by more than most variants move them
// (docs/reconstruction-log.md, "The noise floor of eight seeds"), so variants are compared on
// such summaries, not on one run.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace e2egs::host {

// One figure of a run's metrics.json: its key path ("ate.se3.rmse_percent_of_length") and how a
// table shows it.
struct RunFigureColumn {
  std::string_view key;
  std::string_view label;
  int decimals = 2;
  // A figure later builds added to metrics.json: a run written before has none, where any other
  // missing key inside a present section is a broken file.
  bool added_later = false;
};

// wall time, Gaussians, ATE SE(3) (% of the path, m), the rotation RMSE in degrees under the
// orientations' own alignment, ATE Sim(3) (% of the path, scale), PSNR and SSIM colour-corrected,
// PSNR raw.
const std::vector<RunFigureColumn>& run_figure_columns();

struct RunFigures {
  std::filesystem::path metrics;  // the metrics.json read
  std::string status;             // "complete", "interrupted", "diverged: ..."
  long long seed = 0;
  // One per run_figure_columns() entry. Empty where the run has no such figure: no ground truth
  // (no "ate"), no frames (no "images"), or an evaluation that failed ({"error": ...}, kept in
  // `notes`). NaN where metrics.json holds null (how JSON writes a non-finite number).
  std::vector<std::optional<double>> values;
  std::vector<std::string> notes;
};

// Reads `folder_or_metrics`/metrics.json, or the file itself when it is not a folder. Throws
// InputError naming the file and the key for a missing file, malformed JSON, a missing field or a
// field of the wrong type.
RunFigures read_run_figures(const std::filesystem::path& folder_or_metrics);

// Statistics of one figure over the runs where it is finite (median: the mean of the two middle
// values for an even count); count 0 leaves the rest NaN.
struct FigureStatistics {
  size_t count = 0;       // runs with a finite value
  size_t non_finite = 0;  // runs whose value is NaN
  double mean, median, min, max;
};
FigureStatistics figure_statistics(const std::vector<RunFigures>& runs, size_t column);

}  // namespace e2egs::host
