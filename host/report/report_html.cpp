#include "host/report/report_html.hpp"

#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/io/png_bytes.hpp"
#include "host/report/svg_plot.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace e2egs::host {
namespace {

using report::escape_html;
using report::PlotOptions;
using report::PlotSeries;
using report::svg_line_plot;

constexpr const char* kEstimateColour = "#1f77b4";
constexpr const char* kGroundTruthColour = "#444444";
constexpr const char* kStageColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                         "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:24px;color:#222;max-width:1100px}
h1{font-size:22px}h2{font-size:17px;margin-top:28px;border-bottom:1px solid #ddd}
table{border-collapse:collapse}td,th{padding:3px 12px;border-bottom:1px solid #eee;text-align:left}
td.v{font-family:monospace;text-align:right}.plots{display:flex;flex-wrap:wrap;gap:12px}
.pair{display:flex;gap:8px;margin:8px 0}.pair figure{margin:0}
.pair img{width:384px;image-rendering:pixelated;border:1px solid #ccc}
figcaption{font-size:12px;color:#555}.missing{width:384px;height:96px;border:1px dashed #bbb;color:#888;
display:flex;align-items:center;justify-content:center}.none{color:#888})";

// Positions projected on two axes (0 = x, 1 = y, 2 = z).
std::vector<std::pair<double, double>> project(const std::vector<Eigen::Vector3d>& p, int a, int b) {
  std::vector<std::pair<double, double>> out;
  out.reserve(p.size());
  for (const Eigen::Vector3d& v : p) out.emplace_back(v[a], v[b]);
  return out;
}

std::string trajectory_view(const ReportData& r, int a, int b, const char* title) {
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  std::vector<PlotSeries> series;
  if (!r.groundtruth.empty()) series.push_back({"ground truth", kGroundTruthColour, project(r.groundtruth, a, b)});
  if (!r.estimate.empty()) series.push_back({"estimate", kEstimateColour, project(r.estimate, a, b)});
  PlotOptions o;
  o.title = title;
  o.x_label = kAxis[a];
  o.y_label = kAxis[b];
  o.equal_aspect = true;
  return svg_line_plot(series, o);
}

std::string picture(const ReportPicture& p, const std::string& label) {
  if (p.empty()) return fmt::format("<figure><div class=\"missing\">no {}</div></figure>", escape_html(label));
  const std::vector<uint8_t> png = p.png.empty() ? png_bytes_of_file(p.file) : p.png;
  return fmt::format("<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption></figure>",
                     escape_html(label), base64_encode(png));
}

}  // namespace

std::string base64_encode(const std::vector<uint8_t>& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t{bytes[i]} << 16) | (i + 1 < bytes.size() ? uint32_t{bytes[i + 1]} << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t{bytes[i + 2]} : 0);
    out += kDigits[(n >> 18) & 63];
    out += kDigits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[n & 63] : '=';
  }
  return out;
}

void add_trajectory_evaluation(ReportData& report, const AteResult& ate) {
  report.estimate.clear();
  report.groundtruth.clear();
  report.ate_over_time.clear();
  for (const StampedPose& p : ate.aligned_estimate) report.estimate.push_back(p.T_world_camera.translation());
  for (const StampedPose& p : ate.matched_groundtruth) report.groundtruth.push_back(p.T_world_camera.translation());
  for (const PoseError& e : ate.errors) report.ate_over_time.emplace_back(e.t_estimate, e.error);
  const auto row = [&](const std::string& name, double v) { report.metrics.emplace_back(name, fmt::format("{:.6g}", v)); };
  report.metrics.emplace_back("ATE alignment", std::string(alignment_name(ate.alignment)));
  report.metrics.emplace_back("ATE matched poses", fmt::format("{}", ate.matched));
  row("ATE RMSE", ate.rmse);
  row("ATE mean", ate.mean);
  row("ATE median", ate.median);
  row("ATE max", ate.max);
  row("ATE std", ate.stddev);
  row("rotation RMSE, degrees (evo: this alignment)", ate.rotation_rmse_deg);
  row("rotation RMSE, degrees (orientations aligned alone)", ate.orientation_rmse_deg);
  if (ate.alignment == Alignment::Sim3) row("alignment scale", ate.scale);
  row("ground-truth length", ate.groundtruth_length);
}

std::string render_report_html(const ReportData& r) {
  std::string html = fmt::format("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                                 "<title>{0}</title>\n<style>{1}</style>\n</head>\n<body>\n<h1>{0}</h1>\n",
                                 escape_html(r.title), kStyle);

  html += "<h2>Metrics</h2>\n";
  if (r.metrics.empty()) {
    html += "<p class=\"none\">no metrics</p>\n";
  } else {
    html += "<table>\n";
    for (const auto& [name, value] : r.metrics)
      html += fmt::format("<tr><th>{}</th><td class=\"v\">{}</td></tr>\n", escape_html(name), escape_html(value));
    html += "</table>\n";
  }

  html += "<h2>Trajectory</h2>\n<div class=\"plots\">\n";
  html += trajectory_view(r, 0, 2, "top view (x-z)");
  html += trajectory_view(r, 2, 1, "side view (z-y)");
  PlotOptions ate;
  ate.title = "ATE over time";
  ate.x_label = "time (s)";
  ate.y_label = "position error";
  html += svg_line_plot({{"", kEstimateColour, r.ate_over_time, true}}, ate);
  html += "</div>\n";

  html += "<h2>Losses</h2>\n<div class=\"plots\">\n";
  if (r.losses.empty()) html += svg_line_plot({}, {.title = "loss", .x_label = "iteration", .y_label = "loss", .log_y = true});
  for (size_t i = 0; i < r.losses.size(); ++i) {
    PlotOptions o;
    o.title = r.losses[i].stage;
    o.x_label = "iteration";
    o.y_label = "loss";
    o.log_y = true;
    html += svg_line_plot({{r.losses[i].stage, kStageColours[i % std::size(kStageColours)], r.losses[i].points}}, o);
  }
  html += "</div>\n";

  html += "<h2>Renders and ground truth</h2>\n";
  if (r.images.empty()) html += "<p class=\"none\">no images</p>\n";
  for (const ReportImagePair& pair : r.images) {
    html += "<div class=\"pair\">";
    html += picture(pair.render, "render " + pair.caption);
    html += picture(pair.groundtruth, "ground truth " + pair.caption);
    html += "</div>\n";
  }
  html += "</body>\n</html>\n";
  return html;
}

void write_report_html(const std::filesystem::path& path, const ReportData& report) {
  const std::string html = render_report_html(report);
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "wb");
    if (!f) throw_in_file(path, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fwrite(html.data(), 1, html.size(), f);
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) throw_in_file(path, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

}  // namespace e2egs::host
