// e2egs depth: the depth of one view from the events of a time range at known poses (the space
// sweep of host/pipeline/event_depth.hpp), compared with a ground-truth depth image when given;
// or, with --focus-profile, how the sweep's focus changes when the trajectory is bent at one time
// (what a focus-maximising tracker or bundle adjustment would see: docs/reconstruction-log.md).

#include "host/camera/calibration_io.hpp"
#include "host/geometry/se3.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/event_depth.hpp"
#include "tools/commands.hpp"
#include "tools/event_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace e2egs::tools {
namespace {

namespace fs = std::filesystem;
using host::InputError;

struct DepthOptions {
  EventWindowOptions window;
  fs::path trajectory, calib, out, groundtruth;
  std::optional<double> reference_time;
  host::pipeline::EventDepthSettings sweep;
  // --focus-profile: the time the trajectory is bent at, the bend's half-width, its steps, and the
  // depth at which a step and its compensating pan move a point on the optical axis alike.
  std::optional<double> profile_time;
  double profile_width = 0.05, profile_translation = 0.01, profile_rotation_deg = 0.2;
  std::optional<double> profile_depth;
};

// Focus change when the pose at every time t is moved by Exp(w(t) delta), w a hat of half-width
// `profile_width` around `profile_time` (to first order, one knot of a piecewise-geodesic
// trajectory moved by delta), for each camera axis and for the step-for-pan and step-for-tilt
// combinations that leave a point at `profile_depth` on the optical axis where it was. The
// reference view stays the unbent one.
void print_focus_profile(const DepthOptions& o, const host::EventStream& events, const host::PinholeCamera& camera,
                         const std::function<Eigen::Isometry3d(double)>& world_to_camera) {
  const double T = *o.profile_time, width = o.profile_width;
  const double depth = o.profile_depth.value_or(2.0 / (1.0 / o.sweep.depth_min + 1.0 / o.sweep.depth_max));
  host::pipeline::EventDepthSettings sweep = o.sweep;
  sweep.depth_map = false;
  const Eigen::Isometry3d reference = world_to_camera(o.reference_time.value_or(o.window.t0));
  auto focus = [&](const host::Vector6d& delta) {
    auto bent = [&](double t) {
      const double w = std::max(0.0, 1.0 - std::abs(t - T) / width);
      return w > 0 ? Eigen::Isometry3d(host::se3_exp(w * delta) * world_to_camera(t)) : world_to_camera(t);
    };
    return host::pipeline::event_depth(events, 0, events.size(), camera, bent, reference, sweep).focus;
  };
  const double at_trajectory = focus(host::Vector6d::Zero());
  const double rotation = o.profile_rotation_deg * M_PI / 180.0;
  fmt::print("focus {:.4f} at the trajectory; bent at {} s (half-width {} s): focus change per multiple of the step "
             "({} scene units, {} degrees; combinations at depth {:.3f})\n",
             at_trajectory, T, width, o.profile_translation, o.profile_rotation_deg, depth);
  const std::array<double, 6> multiples{-2.0, -1.0, -0.5, 0.5, 1.0, 2.0};
  fmt::print("{:<14}", "direction");
  for (double m : multiples) fmt::print(" {:>+9.1f}", m);
  fmt::print("\n");
  auto row = [&](const char* name, const host::Vector6d& unit) {
    fmt::print("{:<14}", name);
    for (double m : multiples) fmt::print(" {:>+9.4f}", focus(m * unit) - at_trajectory);
    fmt::print("\n");
  };
  const char* axes[6] = {"x", "y", "z", "rot x (tilt)", "rot y (pan)", "rot z (roll)"};
  for (int a = 0; a < 6; ++a) {
    host::Vector6d unit = host::Vector6d::Zero();
    unit[a] = a < 3 ? o.profile_translation : rotation;
    row(axes[a], unit);
  }
  // delta = [rho; theta] moves a camera point X by rho + theta x X; for X = (0, 0, Z) that is
  // (rho_x + theta_y Z, rho_y - theta_x Z, rho_z).
  host::Vector6d step_for_pan = host::Vector6d::Zero(), step_for_tilt = host::Vector6d::Zero();
  step_for_pan[0] = o.profile_translation, step_for_pan[4] = -o.profile_translation / depth;
  step_for_tilt[1] = o.profile_translation, step_for_tilt[3] = o.profile_translation / depth;
  row("x for pan", step_for_pan);
  row("y for tilt", step_for_tilt);
}

// Median relative error, share within 10%, and coverage of the kept depths against a ground truth.
void compare(const host::pipeline::DepthImage& estimate, const fs::path& groundtruth) {
  const host::Image truth = host::read_image(groundtruth);
  if (truth.size.width != estimate.width || truth.size.height != estimate.height || truth.size.channels != 1)
    throw InputError(fmt::format("{}: {}x{} with {} channels; the sweep is {}x{}, one channel", groundtruth.string(),
                                 truth.size.width, truth.size.height, truth.size.channels, estimate.width,
                                 estimate.height));
  std::vector<double> errors;
  for (size_t p = 0; p < estimate.depth.size(); ++p)
    if (estimate.depth[p] > 0 && truth.pixels[p] > 0) errors.push_back(std::abs(estimate.depth[p] / truth.pixels[p] - 1.0));
  if (errors.empty()) {
    fmt::print("ground truth: no pixel with both depths\n");
    return;
  }
  const size_t within = size_t(std::count_if(errors.begin(), errors.end(), [](double e) { return e <= 0.1; }));
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  fmt::print("ground truth {}: {} pixels compared, median relative error {:.4f}, {:.1f}% within 10%\n",
             groundtruth.string(), errors.size(), errors[errors.size() / 2], 100.0 * within / errors.size());
}

void run_depth(const DepthOptions& o) {
  const EventInput in = read_event_window(o.window);
  const fs::path calib = o.calib.empty() ? in.file.parent_path() / "calib.txt" : o.calib;
  const host::CameraModel model = host::read_ecd_calibration(calib, in.sensor);
  const host::PinholeIntrinsics& k = model.intrinsics();
  const host::PinholeCamera camera{float(k.fx), float(k.fy), float(k.cx), float(k.cy), in.sensor.width, in.sensor.height};
  const host::Trajectory trajectory = host::read_tum(o.trajectory);
  if (trajectory.empty()) host::throw_in_file(o.trajectory, "holds no poses");
  const double reference = o.reference_time.value_or(o.window.t0);
  for (const auto& [flag, t] : {std::pair{"--t0", o.window.t0}, {"--t1", o.window.t1}, {"--reference-time", reference}})
    if (!(t >= trajectory.start_time() && t <= trajectory.end_time()))  // NaN too
      throw InputError(fmt::format("{} {} s is outside the span [{}, {}] s of the trajectory {}", flag, t,
                                   trajectory.start_time(), trajectory.end_time(), o.trajectory.string()));
  // TUM files hold camera-to-world; the sweep takes world-to-camera.
  auto world_to_camera = [&](double t) {
    return trajectory.pose_at(t, host::OutOfRange::Clamp).inverse(Eigen::Isometry);
  };
  if (o.profile_time) {
    if (*o.profile_time < o.window.t0 || *o.profile_time > o.window.t1)
      throw InputError(fmt::format("--focus-profile {} s is outside [--t0, --t1] = [{}, {}] s", *o.profile_time,
                                   o.window.t0, o.window.t1));
    print_focus_profile(o, in.events, camera, world_to_camera);
    return;
  }
  const auto result = host::pipeline::event_depth(in.events, 0, in.events.size(), camera, world_to_camera,
                                                  world_to_camera(reference), o.sweep);
  fmt::print("{} events, {} used; {} of {} pixels kept ({:.1f}%); focus {:.4f}\n", in.events.size(),
             result.events_used, result.pixels_kept, camera.pixels(), 100.0 * result.pixels_kept / camera.pixels(),
             result.focus);
  host::write_image(o.out, camera.width, camera.height, 1, result.depth.depth);
  if (!o.groundtruth.empty()) compare(result.depth, o.groundtruth);
}

}  // namespace

void register_depth(CLI::App& app) {
  auto o = std::make_shared<DepthOptions>();
  CLI::App* command = app.add_subcommand(
      "depth", "Depth of one view from the events of [t0, t1) at known poses (space sweep, EMVS)");
  command->footer(
      "Every event's viewing ray, at the trajectory's pose at its time, votes into planes of the reference\n"
      "view uniform in inverse depth; a pixel keeps the depth of most votes where it stands out\n"
      "(docs/reconstruction-log.md). --out gets camera z per pixel, 0 where none was kept (EXR keeps the values).\n"
      "With --groundtruth-depth (e.g. a frame of the simulator's depth.txt) the errors are printed.\n"
      "--focus-profile T prints instead how the focus changes when every pose near T is moved by\n"
      "Exp(w(t) delta) (w: a hat of --profile-width around T), along each camera axis and along the step-\n"
      "for-pan and step-for-tilt combinations that keep a point at --profile-depth on the optical axis.");
  add_event_window_options(*command, o->window);
  command->add_option("--trajectory", o->trajectory, "TUM trajectory, camera-to-world")->required()->check(CLI::ExistingFile);
  command->add_option("--calib", o->calib, "ECD calib.txt (default: beside the events)");
  command->add_option("--reference-time", o->reference_time, "Time of the view whose depth is swept (default: t0)");
  command->add_option("--planes", o->sweep.planes, "Depth planes")->capture_default_str()->check(CLI::Range(2u, 4096u));
  command->add_option("--depth-min", o->sweep.depth_min, "Nearest plane")->capture_default_str()->check(positive_number());
  command->add_option("--depth-max", o->sweep.depth_max, "Farthest plane")->capture_default_str()->check(positive_number());
  command->add_option("--out", o->out, "Depth image (.exr keeps metres; .png is scaled); required without --focus-profile");
  command->add_option("--groundtruth-depth", o->groundtruth, "Depth image to compare with")->check(CLI::ExistingFile);
  command->add_option("--focus-profile", o->profile_time,
                      "Instead of a depth image: print the focus change when the trajectory is bent at this time");
  command->add_option("--profile-width", o->profile_width, "Half-width of the bend, seconds (a knot interval)")
      ->capture_default_str()->check(positive_number());
  command->add_option("--profile-translation", o->profile_translation, "Translation step, scene units")
      ->capture_default_str()->check(positive_number());
  command->add_option("--profile-rotation", o->profile_rotation_deg, "Rotation step, degrees")
      ->capture_default_str()->check(positive_number());
  command->add_option("--profile-depth", o->profile_depth,
                      "Depth of the step-for-pan combinations (default: harmonic mean of the depth range)")
      ->check(positive_number());
  command->callback([o] {
    if (!(o->sweep.depth_max > o->sweep.depth_min))
      throw InputError(fmt::format("--depth-max ({}) must be greater than --depth-min ({})", o->sweep.depth_max,
                                   o->sweep.depth_min));
    if (o->out.empty() && !o->profile_time) throw InputError("--out is required (or --focus-profile)");
    if (!o->out.empty() && o->profile_time) throw InputError("--focus-profile prints a table and writes no --out");
    run_depth(*o);
  });
}

}  // namespace e2egs::tools
