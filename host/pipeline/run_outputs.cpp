#include "host/pipeline/run_outputs.hpp"

#include "host/eval/ate_json.hpp"
#include "host/eval/depth_eval.hpp"
#include "host/eval/frame_list.hpp"
#include "host/eval/image_eval.hpp"
#include "host/eval/trajectory_metrics.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/gaussian_ply.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/report/report_html.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>

namespace e2egs::host::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_text(const fs::path& path, const std::string& text) {
  write_atomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw InputError(fmt::format("{}: write failed", tmp.string()));
  });
}

}  // namespace

void write_state(const fs::path& out, Reconstruction& reconstruction, const Config& config) {
  write_tum(out / "trajectory.txt", reconstruction.trajectory().camera_to_world());
  const auto gaussians = reconstruction.gaussians();
  write_gaussian_ply(out / "gaussians.ply", gaussians);
  write_config(out / "config.toml", config);
}

std::string write_evaluation(const fs::path& out, Reconstruction& reconstruction, const Config& config,
                             const RunContext& context) {
  json metrics;
  metrics["status"] = context.status;
  metrics["device"] = context.device;
  metrics["data"] = context.data;
  metrics["wall_seconds"] = context.wall_seconds;
  metrics["gaussians"] = reconstruction.gaussians().size();
  metrics["knots"] = reconstruction.trajectory().size();
  metrics["iterations"] = reconstruction.total_iterations();
  metrics["events_used"] = reconstruction.events_used();
  metrics["seed"] = config.run.seed;
  json stages = json::array();
  for (const StageStatistics& s : reconstruction.stages())
    stages.push_back({{"stage", s.name},
                      {"runs", s.runs},
                      {"iterations", s.iterations},
                      {"seconds", s.seconds},
                      {"windows", s.windows},
                      {"longest_window_events", s.longest_window_events}});
  metrics["stages"] = stages;
  if (const auto& motion = reconstruction.initial_motion()) {
    const double chunk = reconstruction.boundaries()[1] - reconstruction.boundaries()[0];
    metrics["initial_motion"] = {{"focus", motion->focus},
                                 {"focus_without_motion", motion->still_focus},
                                 {"sweeps", motion->evaluations},
                                 {"translation_per_chunk", motion->twist.head<3>().norm() * chunk},
                                 {"rotation_degrees_per_chunk", motion->twist.tail<3>().norm() * chunk * 180.0 / M_PI}};
  }
  if (!reconstruction.window_depths().empty()) {
    json sweeps = json::array();
    for (const Reconstruction::WindowDepth& w : reconstruction.window_depths())
      sweeps.push_back({{"last_chunk", w.last_chunk}, {"t0", w.t0}, {"t1", w.t1}, {"pixels_kept", w.pixels_kept},
                        {"gaussians_moved", w.moved}});
    metrics["window_depth"] = sweeps;
  }
  if (!reconstruction.roll_sweeps().empty()) {
    json sweeps = json::array();
    for (const Reconstruction::RollSweep& r : reconstruction.roll_sweeps())
      sweeps.push_back({{"last_chunk", r.last_chunk}, {"t0", r.t0}, {"t1", r.t1},
                        {"rate_degrees_per_second", r.rate * 180.0 / M_PI}, {"focus_before", r.focus_before},
                        {"focus", r.focus}});
    metrics["roll_sweep"] = sweeps;
  }
  if (!reconstruction.insertions().empty()) {
    json insertions = json::array();
    for (const Reconstruction::Insertion& i : reconstruction.insertions())
      insertions.push_back({{"chunk", i.chunk}, {"room", i.room}, {"candidates", i.candidates}, {"added", i.added}});
    metrics["insertions"] = insertions;
  }
  auto tracking_errors = [](const std::vector<Reconstruction::TrackingError>& errors) {
    // Per chunk [x, y, z] in scene units and [x, y, z] in degrees (camera frame), and their RMS norms.
    auto parts = [](const Vector6d& e) {
      const Eigen::Vector3d degrees = e.tail<3>() * (180.0 / M_PI);
      return json{{"translation", {e[0], e[1], e[2]}}, {"rotation_degrees", {degrees[0], degrees[1], degrees[2]}}};
    };
    json per_chunk = json::array();
    double tracked_t = 0, tracked_r = 0, seed_t = 0, seed_r = 0;
    for (const Reconstruction::TrackingError& e : errors) {
      per_chunk.push_back({{"chunk", e.chunk}, {"tracked", parts(e.tracked)}, {"seed", parts(e.seed)},
                           {"true_motion", parts(e.motion)}});
      tracked_t += e.tracked.head<3>().squaredNorm(), tracked_r += e.tracked.tail<3>().squaredNorm();
      seed_t += e.seed.head<3>().squaredNorm(), seed_r += e.seed.tail<3>().squaredNorm();
    }
    const double n = std::max<double>(1, errors.size()), degrees = 180.0 / M_PI;
    return json{{"chunks", errors.size()},
                {"rms_translation", std::sqrt(tracked_t / n)},
                {"rms_rotation_degrees", std::sqrt(tracked_r / n) * degrees},
                {"seed_rms_translation", std::sqrt(seed_t / n)},
                {"seed_rms_rotation_degrees", std::sqrt(seed_r / n) * degrees},
                {"per_chunk", per_chunk}};
  };
  if (config.tracking.groundtruth_oracle && !reconstruction.oracle_tracking_errors().empty())
    metrics["tracking_oracle"]["online"] = tracking_errors(reconstruction.oracle_tracking_errors());
  if (config.tracking.retrack_final && !reconstruction.retracking_errors().empty())
    metrics["tracking_oracle"]["retrack"] = tracking_errors(reconstruction.retracking_errors());

  ReportData report;
  report.metrics.push_back({"status", context.status});
  report.metrics.push_back({"device", context.device});
  report.metrics.push_back({"wall time", fmt::format("{:.1f} s", context.wall_seconds)});
  report.metrics.push_back({"Gaussians", fmt::format("{}", reconstruction.gaussians().size())});
  report.metrics.push_back({"iterations", fmt::format("{}", reconstruction.total_iterations())});

  const Trajectory estimate = reconstruction.trajectory().camera_to_world();
  for (const StampedPose& p : estimate.poses()) report.estimate.push_back(p.T_world_camera.translation());
  double sim3_scale = 1.0;  // puts the map's depth in the ground truth's units
  if (context.groundtruth && !context.groundtruth->empty()) {
    json ate;
    for (Alignment a : {Alignment::Se3, Alignment::Sim3}) {
      try {
        const AteResult r = compute_ate(estimate, *context.groundtruth, {a, 0.01});
        ate[std::string(alignment_name(a))] = ate_summary_json(r);
        if (a == Alignment::Sim3) {
          sim3_scale = r.scale;
          report.estimate.clear();
          add_trajectory_evaluation(report, r);
        } else {
          report.metrics.push_back({"ATE SE(3) RMSE", fmt::format("{:.4f} m ({:.2f}% of {:.3f} m)", r.rmse,
                                                                  ate_percent_of_length(r),
                                                                  r.matched_groundtruth_length)});
        }
      } catch (const InputError& e) {
        ate[std::string(alignment_name(a))] = {{"error", e.what()}};
      }
    }
    metrics["ate"] = ate;
  }

  // One render per time at the ground-truth frame and depth-frame times inside the trajectory's span:
  // the image to score against the frames, the expected depth against the depth frames (events teach
  // depth weakly, and this says how much of it the map holds; docs/reconstruction-log.md).
  auto listed_frames = [](const fs::path& list) {
    return !list.empty() && fs::exists(list) ? read_frame_list(list) : std::vector<ListedFrame>{};
  };
  const std::vector<ListedFrame> frames = listed_frames(context.frame_list);
  const std::vector<ListedFrame> depth_frames = listed_frames(context.depth_list);
  const double t_begin = reconstruction.boundaries().front(), t_end = reconstruction.boundaries().back();
  struct Wanted {
    const ListedFrame* frame = nullptr;
    const ListedFrame* depth = nullptr;
  };
  std::map<double, Wanted> times;
  for (const ListedFrame& f : frames)
    if (f.t >= t_begin && f.t <= t_end) times[f.t].frame = &f;
  for (const ListedFrame& f : depth_frames)
    if (f.t >= t_begin && f.t <= t_end) times[f.t].depth = &f;
  if (!times.empty()) fs::create_directories(out / "renders");
  std::vector<std::pair<double, std::string>> rendered, depths;
  for (const auto& [t, wanted] : times) {
    const SplatImages view = reconstruction.render_at(t);
    if (wanted.frame) {
      const std::string name = fmt::format("render_{:06d}.png", rendered.size());
      write_image(out / "renders" / name, view.width, view.height, 1, view.intensity);
      rendered.push_back({t, name});
      if (report.images.size() < 6 && rendered.size() % std::max<size_t>(1, frames.size() / 6) == 1)
        report.images.push_back(
            {fmt::format("t = {:.3f} s", t), {{}, out / "renders" / name}, {{}, wanted.frame->path}});
    }
    if (wanted.depth) {
      const std::string name = fmt::format("depth_{:06d}.exr", depths.size());
      write_image(out / "renders" / name, view.width, view.height, 1, expected_depth(view));
      depths.push_back({t, name});
    }
  }
  if (!rendered.empty()) {
    write_frame_list(out / "renders" / "images.txt", rendered);
    try {
      const ImageEvaluation eval = evaluate_renders(out / "renders" / "images.txt", context.frame_list);
      metrics["images"] = {{"matched", eval.matched},          {"psnr", eval.psnr},
                           {"psnr_corrected", eval.psnr_corrected}, {"ssim", eval.ssim},
                           {"ssim_corrected", eval.ssim_corrected}};
      report.metrics.push_back({"PSNR (colour-corrected)", fmt::format("{:.2f} dB", eval.psnr_corrected)});
      report.metrics.push_back({"SSIM (colour-corrected)", fmt::format("{:.3f}", eval.ssim_corrected)});
      report.metrics.push_back({"PSNR (raw)", fmt::format("{:.2f} dB", eval.psnr)});
    } catch (const InputError& e) {
      metrics["images"] = {{"error", e.what()}};
    }
  }
  if (!depths.empty()) {
    write_frame_list(out / "renders" / "depth.txt", depths);
    try {
      const DepthEvaluation eval = evaluate_depths(out / "renders" / "depth.txt", context.depth_list, sim3_scale);
      metrics["depth"] = {{"matched", eval.matched},
                          {"scale", eval.scale},
                          {"median_relative_error", eval.median_relative_error},
                          {"median_relative_error_best_scale", eval.median_relative_error_best},
                          {"plane_median_relative_error", eval.plane_median_relative_error},
                          {"inverse_depth_correlation", eval.inverse_depth_correlation}};
      report.metrics.push_back({"depth, median relative error (each frame's best scale; a plane)",
                                fmt::format("{:.1f}% ({:.1f}%)", 100 * eval.median_relative_error_best,
                                            100 * eval.plane_median_relative_error)});
    } catch (const InputError& e) {
      metrics["depth"] = {{"error", e.what()}};
    }
  }

  std::map<std::string, size_t> curve_of;
  for (const LossSample& s : reconstruction.losses()) {
    auto [it, added] = curve_of.try_emplace(s.stage, report.losses.size());
    if (added) report.losses.push_back({s.stage, {}});
    report.losses[it->second].points.push_back({double(s.iteration), s.loss});
  }
  const std::string text = metrics.dump(2);
  write_text(out / "metrics.json", text + "\n");
  write_report_html(out / "report.html", report);
  return text;
}

}  // namespace e2egs::host::pipeline
