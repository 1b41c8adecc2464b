#pragma once
// A reconstruction report as one self-contained HTML file: plots are inline SVG and pictures are
// base64 PNG data URIs, so the file can be mailed, archived or opened offline and shows the same.
// Every part is optional; a part without data says so instead of failing.

#include "host/eval/trajectory_metrics.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace e2egs::host {

// A picture given either as PNG bytes or as an image file (PNG embedded as it is; other formats
// OpenImageIO reads are converted). Neither: shown as missing.
struct ReportPicture {
  std::vector<uint8_t> png;
  std::filesystem::path file;
  bool empty() const { return png.empty() && file.empty(); }
};

struct ReportImagePair {
  std::string caption;  // e.g. "t = 1.250 s"
  ReportPicture render, groundtruth;
};

struct LossCurve {
  std::string stage;  // "init", "tracking", "mapping", ...
  std::vector<std::pair<double, double>> points;  // (iteration, loss); drawn on a log scale
};

struct ReportData {
  std::string title = "E2EGS reconstruction";
  std::vector<std::pair<std::string, std::string>> metrics;  // (name, formatted value), in order
  // Camera positions, world frame; the estimate aligned to the ground truth when there is one.
  std::vector<Eigen::Vector3d> estimate, groundtruth;
  std::vector<std::pair<double, double>> ate_over_time;  // (time s, error)
  std::vector<LossCurve> losses;
  std::vector<ReportImagePair> images;
};

// Estimate and ground-truth positions and the ATE over time from an ATE result (the aligned,
// matched poses), plus its statistics as metrics rows.
void add_trajectory_evaluation(ReportData& report, const AteResult& ate);

// The page. Throws InputError naming an image file that cannot be read.
std::string render_report_html(const ReportData& report);
// The page, written atomically.
void write_report_html(const std::filesystem::path& path, const ReportData& report);

// RFC 4648 base64 (with padding).
std::string base64_encode(const std::vector<uint8_t>& bytes);

}  // namespace e2egs::host
