#include "host/eval/run_summary.hpp"

#include "host/io/json_node.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace e2egs::host {

const std::vector<RunFigureColumn>& run_figure_columns() {
  static const std::vector<RunFigureColumn> columns = {
      {"wall_seconds", "wall s", 1},
      {"gaussians", "Gaussians", 0},
      {"ate.se3.rmse_percent_of_length", "SE(3) %", 2},
      {"ate.se3.rmse", "SE(3) m", 4},
      {"ate.se3.orientation_rmse_deg", "rotation deg", 2, true},
      {"ate.sim3.rmse_percent_of_length", "Sim(3) %", 2},
      {"ate.sim3.scale", "scale", 3},
      {"images.psnr_corrected", "PSNR cc dB", 2},
      {"images.ssim_corrected", "SSIM cc", 3},
      {"images.psnr", "PSNR raw dB", 2},
  };
  return columns;
}

namespace {

// The value at a dotted key path. A figure whose top-level section ("ate", "images") is absent, or
// whose section holds {"error": ...} because that evaluation failed, is no figure, nor is an
// `optional_leaf` key the section lacks (RunFigureColumn::added_later); anything else missing or
// mistyped is a broken file.
std::optional<double> figure_at(const JsonNode& node, std::string_view key, bool optional_section,
                                bool optional_leaf, std::vector<std::string>& notes) {
  const size_t dot = key.find('.');
  const std::string part(key.substr(0, dot));
  if (dot == std::string_view::npos) {
    if (optional_leaf && node.is_object() && !node.has(part.c_str())) return std::nullopt;
    const JsonNode value = node[part.c_str()];
    if (value.is_null()) return std::numeric_limits<double>::quiet_NaN();  // JSON's spelling of NaN
    return value.number();
  }
  if (optional_section && node.is_object() && !node.has(part.c_str())) return std::nullopt;
  const JsonNode section = node[part.c_str()];
  if (section.has("error")) {
    const std::string note = fmt::format("{}: {}", section.path(), section["error"].string());
    if (std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
    return std::nullopt;
  }
  return figure_at(section, key.substr(dot + 1), false, optional_leaf, notes);
}

}  // namespace

RunFigures read_run_figures(const std::filesystem::path& folder_or_metrics) {
  std::error_code ec;
  if (!std::filesystem::exists(folder_or_metrics, ec))
    throw_in_file(folder_or_metrics, "no such run folder or metrics.json");
  RunFigures run;
  run.metrics = std::filesystem::is_directory(folder_or_metrics, ec) ? folder_or_metrics / "metrics.json"
                                                                      : folder_or_metrics;
  const nlohmann::json document = read_json_file(run.metrics);
  const JsonNode root(run.metrics, document);
  run.status = root["status"].string();
  run.seed = root["seed"].integer();
  for (const RunFigureColumn& column : run_figure_columns())
    // Top-level figures (wall_seconds, gaussians) are always written; sections only with ground truth.
    run.values.push_back(
        figure_at(root, column.key, column.key.find('.') != std::string_view::npos, column.added_later, run.notes));
  return run;
}

FigureStatistics figure_statistics(const std::vector<RunFigures>& runs, size_t column) {
  std::vector<double> values;
  FigureStatistics s;
  for (const RunFigures& run : runs) {
    const std::optional<double>& v = run.values.at(column);
    if (!v) continue;
    if (std::isfinite(*v))
      values.push_back(*v);
    else
      ++s.non_finite;
  }
  s.count = values.size();
  s.mean = s.median = s.min = s.max = std::numeric_limits<double>::quiet_NaN();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  const size_t n = values.size();
  s.mean = sum / static_cast<double>(n);
  s.median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  s.min = values.front();
  s.max = values.back();
  return s;
}

}  // namespace e2egs::host
