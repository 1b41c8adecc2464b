// e2egs eval: trajectory accuracy (ATE, as evo_ape), novel-view quality (PSNR raw and with
// EventNeRF's colour correction, SSIM) and rendered depth of a reconstruction against ground truth.

#include "host/eval/ate_json.hpp"
#include "host/eval/depth_eval.hpp"
#include "host/eval/image_eval.hpp"
#include "host/eval/run_summary.hpp"
#include "host/eval/trajectory_metrics.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/report/report_html.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace e2egs::tools {
namespace {

// Frames shown in the HTML report: evenly spaced over the matched ones.
constexpr size_t kReportFrames = 8;

struct EvalOptions {
  std::filesystem::path est, gt, renders, frames, depths, depth_frames, json, report;
  std::string align = "sim3";
  double max_dt = 0.01, depth_scale = 1.0;
  std::vector<std::filesystem::path> runs;
  bool markdown = false;
};

nlohmann::json trajectory_json(const EvalOptions& o, const host::Trajectory& est, const host::Trajectory& gt,
                               const host::AteResult& a) {
  nlohmann::json errors = nlohmann::json::array();
  for (const host::PoseError& e : a.errors)
    errors.push_back({{"t", e.t_estimate},
                      {"t_groundtruth", e.t_groundtruth},
                      {"error", e.error},
                      {"rotation_error_deg", e.rotation_error_deg}});
  nlohmann::json rotation = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rotation.push_back({a.rotation(i, 0), a.rotation(i, 1), a.rotation(i, 2)});
  nlohmann::json j = host::ate_summary_json(a);
  j["estimate"] = o.est.string();
  j["groundtruth"] = o.gt.string();
  j["max_dt"] = o.max_dt;
  j["estimate_poses"] = est.size();
  j["groundtruth_poses"] = gt.size();
  j["rotation"] = rotation;
  j["translation"] = {a.translation.x(), a.translation.y(), a.translation.z()};
  j["errors"] = errors;
  return j;
}

nlohmann::json images_json(const EvalOptions& o, const std::filesystem::path& render_list,
                           const host::ImageEvaluation& e) {
  nlohmann::json frames = nlohmann::json::array();
  for (const host::FrameScore& f : e.frames)
    frames.push_back({{"t", f.t_render}, {"t_groundtruth", f.t_groundtruth}, {"render", f.render.string()},
                      {"groundtruth", f.groundtruth.string()}, {"psnr", f.psnr}, {"psnr_corrected", f.psnr_corrected},
                      {"ssim", f.ssim}, {"ssim_corrected", f.ssim_corrected}});
  return {{"renders", render_list.string()},
          {"frames", o.frames.string()},
          {"max_dt", o.max_dt},
          {"render_count", e.renders},
          {"frame_count", e.groundtruth_frames},
          {"matched", e.matched},
          {"psnr", e.psnr},
          {"psnr_corrected", e.psnr_corrected},
          {"ssim", e.ssim},
          {"ssim_corrected", e.ssim_corrected},
          {"psnr_cap_db", host::kPsnrCapDb},
          {"colour_correction", {{"slope", e.correction.slope}, {"offset", e.correction.offset}}},
          {"per_frame", frames}};
}

nlohmann::json depths_json(const EvalOptions& o, const std::filesystem::path& render_list,
                           const host::DepthEvaluation& e) {
  nlohmann::json frames = nlohmann::json::array();
  for (const host::DepthFrameScore& f : e.frames)
    frames.push_back({{"t", f.t_render},
                      {"t_groundtruth", f.t_groundtruth},
                      {"render", f.render.string()},
                      {"groundtruth", f.groundtruth.string()},
                      {"pixels", f.pixels},
                      {"median_relative_error", f.median_relative_error},
                      {"best_scale", f.best_scale},
                      {"median_relative_error_best_scale", f.median_relative_error_best},
                      {"plane_median_relative_error", f.plane_median_relative_error},
                      {"inverse_depth_correlation", f.inverse_depth_correlation}});
  return {{"renders", render_list.string()},
          {"frames", o.depth_frames.string()},
          {"max_dt", o.max_dt},
          {"scale", e.scale},
          {"render_count", e.renders},
          {"frame_count", e.groundtruth_frames},
          {"matched", e.matched},
          {"median_relative_error", e.median_relative_error},
          {"median_relative_error_best_scale", e.median_relative_error_best},
          {"plane_median_relative_error", e.plane_median_relative_error},
          {"inverse_depth_correlation", e.inverse_depth_correlation},
          {"per_frame", frames}};
}

std::filesystem::path listed_in(const std::filesystem::path& folder_or_list, const char* list_name) {
  std::error_code ec;
  return std::filesystem::is_directory(folder_or_list, ec) ? folder_or_list / list_name : folder_or_list;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  host::write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "w");
    if (!f) host::throw_in_file(path, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fwrite(text.data(), 1, text.size(), f);
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) host::throw_in_file(path, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

// A cell of the runs table: "-" where the run has no such figure, "nan" where it was not finite.
std::string figure_text(const std::optional<double>& v, int decimals) {
  if (!v) return "-";
  if (!std::isfinite(*v)) return "nan";
  return fmt::format("{:.{}f}", *v, decimals);
}

void print_table(const std::vector<std::vector<std::string>>& rows, bool markdown) {
  // Names (the run, its status) left, numbers right, so that a column's decimal points line up.
  const auto is_name = [](size_t column) { return column == 0 || column == 2; };
  std::vector<size_t> widths(rows.front().size(), 0);
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], row[c].size());
  for (size_t r = 0; r < rows.size(); ++r) {
    std::string line = markdown ? "|" : "";
    for (size_t c = 0; c < rows[r].size(); ++c) {
      const std::string& cell = rows[r][c];
      const std::string padded =
          is_name(c) ? fmt::format("{:<{}}", cell, widths[c]) : fmt::format("{:>{}}", cell, widths[c]);
      line += markdown ? " " + padded + " |" : (c ? "  " : "") + padded;
    }
    fmt::print("{}\n", line);
    if (markdown && r == 0) {
      std::string rule = "|";
      for (size_t c = 0; c < widths.size(); ++c) rule += (is_name(c) ? "---" : "--:") + std::string("|");
      fmt::print("{}\n", rule);
    }
  }
}

// --runs: one row per run folder from its metrics.json, then the statistics of each figure.
void summarise_runs(const EvalOptions& o) {
  if (!o.json.empty()) host::check_writable(o.json);
  std::vector<host::RunFigures> runs;
  for (const std::filesystem::path& folder : o.runs) runs.push_back(host::read_run_figures(folder));
  const std::vector<host::RunFigureColumn>& columns = host::run_figure_columns();

  std::vector<std::vector<std::string>> rows;
  rows.push_back({"run", "seed", "status"});
  for (const host::RunFigureColumn& c : columns) rows.back().emplace_back(c.label);
  for (size_t r = 0; r < runs.size(); ++r) {
    rows.push_back({o.runs[r].string(), fmt::format("{}", runs[r].seed), runs[r].status});
    for (size_t c = 0; c < columns.size(); ++c)
      rows.back().push_back(figure_text(runs[r].values[c], columns[c].decimals));
  }
  std::vector<host::FigureStatistics> statistics;
  for (size_t c = 0; c < columns.size(); ++c) statistics.push_back(host::figure_statistics(runs, c));
  const auto add_statistic = [&](const char* name, double host::FigureStatistics::*field) {
    rows.push_back({name, "", ""});
    for (size_t c = 0; c < columns.size(); ++c)
      rows.back().push_back(statistics[c].count ? figure_text(statistics[c].*field, columns[c].decimals) : "-");
  };
  add_statistic("mean", &host::FigureStatistics::mean);
  add_statistic("median", &host::FigureStatistics::median);
  add_statistic("min", &host::FigureStatistics::min);
  add_statistic("max", &host::FigureStatistics::max);
  rows.push_back({"runs with the figure", "", ""});
  for (const host::FigureStatistics& s : statistics) rows.back().push_back(fmt::format("{}", s.count));
  print_table(rows, o.markdown);

  size_t incomplete = 0;
  for (size_t r = 0; r < runs.size(); ++r) {
    for (const std::string& note : runs[r].notes) fmt::print("note: {}: {}\n", o.runs[r].string(), note);
    if (runs[r].status != "complete") ++incomplete;
  }
  for (size_t c = 0; c < columns.size(); ++c)
    if (statistics[c].non_finite)
      fmt::print("note: {} is not finite in {} run(s), left out of its statistics\n", columns[c].key,
                 statistics[c].non_finite);
  if (incomplete) fmt::print("warning: {} of {} runs did not complete (status column)\n", incomplete, runs.size());

  if (o.json.empty()) return;
  nlohmann::json json_runs = nlohmann::json::array(), summary = nlohmann::json::object();
  for (size_t r = 0; r < runs.size(); ++r) {
    nlohmann::json figures = nlohmann::json::object();
    for (size_t c = 0; c < columns.size(); ++c)
      figures[std::string(columns[c].key)] = runs[r].values[c] ? nlohmann::json(*runs[r].values[c]) : nlohmann::json();
    json_runs.push_back({{"run", o.runs[r].string()},
                         {"metrics", runs[r].metrics.string()},
                         {"seed", runs[r].seed},
                         {"status", runs[r].status},
                         {"figures", figures},
                         {"notes", runs[r].notes}});
  }
  for (size_t c = 0; c < columns.size(); ++c) {
    const host::FigureStatistics& s = statistics[c];
    summary[std::string(columns[c].key)] = {{"count", s.count}, {"non_finite", s.non_finite}, {"mean", s.mean},
                                            {"median", s.median}, {"min", s.min}, {"max", s.max}};
  }
  write_text(o.json, nlohmann::json{{"runs", json_runs}, {"summary", summary}}.dump(2) + "\n");
}

void run_eval(const EvalOptions& o) {
  if (!o.runs.empty()) return summarise_runs(o);
  using host::InputError;
  const bool trajectory = !o.est.empty() || !o.gt.empty();
  const bool images = !o.renders.empty() || !o.frames.empty();
  const bool depths = !o.depths.empty() || !o.depth_frames.empty();
  if (!trajectory && !images && !depths)
    throw InputError("nothing to evaluate: give --est and --gt (trajectory), --renders and --frames (images), "
                     "--depths and --depth-frames (depth), or several; or --runs (run folders)");
  if (trajectory && (o.est.empty() || o.gt.empty()))
    throw InputError(o.est.empty() ? "--gt needs --est" : "--est needs --gt");
  if (images && (o.renders.empty() || o.frames.empty()))
    throw InputError(o.renders.empty() ? "--frames needs --renders" : "--renders needs --frames");
  if (depths && (o.depths.empty() || o.depth_frames.empty()))
    throw InputError(o.depths.empty() ? "--depth-frames needs --depths" : "--depths needs --depth-frames");
  const host::Alignment alignment = host::parse_alignment(o.align);
  if (!o.json.empty()) host::check_writable(o.json);
  if (!o.report.empty()) host::check_writable(o.report);

  nlohmann::json json = nlohmann::json::object();
  host::ReportData report;
  if (trajectory) {
    const host::Trajectory est = host::read_tum(o.est), gt = host::read_tum(o.gt);
    host::AteResult a;
    try {
      a = host::compute_ate(est, gt, {alignment, o.max_dt});
    } catch (const InputError& e) {
      throw InputError(fmt::format("{} against {}: {}", o.est.string(), o.gt.string(), e.what()));
    }
    fmt::print("trajectory: {} poses matched within {} s (estimate {}, ground truth {}), alignment {}", a.matched,
               o.max_dt, est.size(), gt.size(), host::alignment_name(a.alignment));
    if (a.alignment == host::Alignment::Sim3) fmt::print(" (scale {:.6g})", a.scale);
    fmt::print("\nATE rmse {:.6g} mean {:.6g} median {:.6g} max {:.6g} min {:.6g} std {:.6g} "
               "(ground-truth length {:.6g})\n",
               a.rmse, a.mean, a.median, a.max, a.min, a.stddev, a.groundtruth_length);
    fmt::print("rotation error (degrees) rmse {:.6g} mean {:.6g} median {:.6g} max {:.6g}; with the orientations' own "
               "alignment rmse {:.6g} max {:.6g}\n",
               a.rotation_rmse_deg, a.rotation_mean_deg, a.rotation_median_deg, a.rotation_max_deg,
               a.orientation_rmse_deg, a.orientation_max_deg);
    json["trajectory"] = trajectory_json(o, est, gt, a);
    host::add_trajectory_evaluation(report, a);
  }
  if (images) {
    const std::filesystem::path list = listed_in(o.renders, "images.txt");
    const host::ImageEvaluation e = host::evaluate_renders(list, o.frames, o.max_dt);
    fmt::print("images: {} renders matched within {} s (renders {}, ground-truth frames {})\n", e.matched, o.max_dt,
               e.renders, e.groundtruth_frames);
    fmt::print("PSNR {:.4f} dB, colour-corrected {:.4f} dB (A {:.6g}, B {:.6g}); SSIM {:.4f}, colour-corrected {:.4f}\n",
               e.psnr, e.psnr_corrected, e.correction.slope, e.correction.offset, e.ssim, e.ssim_corrected);
    json["images"] = images_json(o, list, e);
    report.metrics.emplace_back("frames matched", fmt::format("{}", e.matched));
    report.metrics.emplace_back("PSNR (dB)", fmt::format("{:.4f}", e.psnr));
    report.metrics.emplace_back("PSNR, colour-corrected (dB)", fmt::format("{:.4f}", e.psnr_corrected));
    report.metrics.emplace_back("SSIM", fmt::format("{:.4f}", e.ssim));
    report.metrics.emplace_back("SSIM, colour-corrected", fmt::format("{:.4f}", e.ssim_corrected));
    const size_t shown = std::min(kReportFrames, e.frames.size());
    for (size_t k = 0; k < shown; ++k) {
      const host::FrameScore& f = e.frames[k * e.frames.size() / shown];
      report.images.push_back({fmt::format("t = {:.3f} s, PSNR {:.2f} dB", f.t_render, f.psnr),
                               {{}, f.render},
                               {{}, f.groundtruth}});
    }
  }
  if (depths) {
    const std::filesystem::path list = listed_in(o.depths, "depth.txt");
    const host::DepthEvaluation e = host::evaluate_depths(list, o.depth_frames, o.depth_scale, o.max_dt);
    fmt::print("depth: {} renders matched within {} s (renders {}, ground-truth depths {})\n", e.matched, o.max_dt,
               e.renders, e.groundtruth_frames);
    fmt::print("median relative error {:.4f} at scale {:.6g}, {:.4f} at each frame's best scale; a plane at the "
               "median true depth {:.4f}; inverse-depth correlation {:.4f} (means over frames)\n",
               e.median_relative_error, e.scale, e.median_relative_error_best, e.plane_median_relative_error,
               e.inverse_depth_correlation);
    json["depths"] = depths_json(o, list, e);
    report.metrics.emplace_back("depth frames matched", fmt::format("{}", e.matched));
    report.metrics.emplace_back(fmt::format("depth, median relative error at scale {:.4g}", e.scale),
                                fmt::format("{:.4f}", e.median_relative_error));
    report.metrics.emplace_back("depth, median relative error at each frame's best scale",
                                fmt::format("{:.4f}", e.median_relative_error_best));
    report.metrics.emplace_back("depth, a plane at the median true depth",
                                fmt::format("{:.4f}", e.plane_median_relative_error));
    report.metrics.emplace_back("inverse-depth correlation", fmt::format("{:.4f}", e.inverse_depth_correlation));
  }
  if (!o.json.empty()) write_text(o.json, json.dump(2) + "\n");
  if (!o.report.empty()) {
    report.title = "E2EGS evaluation";
    host::write_report_html(o.report, report);
  }
}

}  // namespace

void register_eval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  auto* command =
      app.add_subcommand("eval", "Trajectory error (ATE), render quality (PSNR, SSIM) and depth against ground truth");
  command->footer(
      "Trajectory: TUM files; poses paired by nearest timestamp within --max-dt (evo's association),\n"
      "positions aligned by Umeyama (sim3: rotation, translation, scale, as IncEventGS reports), and\n"
      "the RMSE, mean, median, max, min and std of the position errors, as evo_ape prints them; the\n"
      "rotation errors in degrees under that alignment (evo_ape -r angle_deg), and under the turn that\n"
      "best matches the orientations alone (a near-straight path leaves the positions' turn loose).\n"
      "Images: --frames is an images.txt ('timestamp relative/path' lines, paths relative to the\n"
      "list); --renders is a folder with its own images.txt (the layout 'e2egs render' writes and 'run'\n"
      "will) or such a list. Renders are paired with frames by nearest timestamp; PSNR raw and after\n"
      "EventNeRF's linear colour correction (one fit over all pairs in log(x^2.2 + 0.1)), SSIM (11x11\n"
      "Gaussian, sigma 1.5, valid windows). PSNR of identical images is capped at 100 dB.\n"
      "Depth: --depths is a folder with a depth.txt (what 'e2egs render --depth' writes) or such a\n"
      "list, --depth-frames the ground truth's depth.txt (the simulator's); per pair the median\n"
      "relative error at --depth-scale (the trajectory's Sim(3) scale puts the map in the ground\n"
      "truth's units) and at the frame's best scale, a plane at the median true depth for reference,\n"
      "and the correlation of inverse depths; pixels where both depths are positive and finite.\n"
      "Runs: --runs takes the output folders of 'e2egs run' (several seeds or variants) and prints one row\n"
      "per run from its metrics.json (seed, status, wall time, Gaussians, ATE SE(3) and Sim(3) as % of\n"
      "the path, PSNR and SSIM colour-corrected, PSNR raw; '-' where a run has no such figure), then each\n"
      "figure's mean, median, min and max over the runs that have it.\n"
      "Conventions: host/eval/trajectory_metrics.hpp, host/eval/image_metrics.hpp, host/eval/depth_eval.hpp,\n"
      "host/eval/run_summary.hpp.");
  command->add_option("--est", o->est, "Estimated trajectory (TUM)");
  command->add_option("--gt", o->gt, "Ground-truth trajectory (TUM)");
  command->add_option("--align", o->align, "Alignment: se3, sim3 or none")->capture_default_str();
  command->add_option("--max-dt", o->max_dt, "Largest timestamp difference of a pair, seconds")
      ->capture_default_str()
      ->check(non_negative_number());
  command->add_option("--renders", o->renders, "Folder of renders with an images.txt (or the list itself)");
  command->add_option("--frames", o->frames, "Ground-truth images.txt");
  command->add_option("--depths", o->depths, "Folder of depth renders with a depth.txt (or the list itself)");
  command->add_option("--depth-frames", o->depth_frames, "Ground-truth depth.txt");
  command->add_option("--depth-scale", o->depth_scale, "Scale applied to the rendered depths (e.g. the Sim(3) scale)")
      ->capture_default_str()
      ->check(positive_number());
  command->add_option("--json", o->json, "Write every number (with per-pose and per-frame values) as JSON");
  auto* report =
      command->add_option("--report", o->report, "Write a self-contained HTML report (plots, metrics, image pairs)");
  auto* runs = command->add_option("--runs", o->runs,
                                   "Run folders of 'e2egs run' (or their metrics.json): a table of their figures and "
                                   "the mean, median, min and max of each");
  auto* markdown = command->add_flag("--markdown", o->markdown, "With --runs: the table in Markdown");
  markdown->needs(runs);
  for (const char* other : {"--est", "--gt", "--align", "--max-dt", "--renders", "--frames", "--depths",
                            "--depth-frames", "--depth-scale"})
    runs->excludes(command->get_option(other));
  runs->excludes(report);
  command->callback([o] { run_eval(*o); });
}

}  // namespace e2egs::tools
