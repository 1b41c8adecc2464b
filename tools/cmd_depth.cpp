// e2egs depth: the depth of one view from the events of a time range at known poses (the space
// sweep of host/pipeline/event_depth.hpp), compared with a ground-truth depth image when given.

#include "host/camera/calibration_io.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/event_depth.hpp"
#include "tools/commands.hpp"
#include "tools/event_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace e2egs::tools {
namespace {

namespace fs = std::filesystem;
using host::InputError;

struct DepthOptions {
  fs::path data, trajectory, calib, out, groundtruth;
  std::string format;
  double t0 = 0, t1 = 0;
  std::optional<double> reference_time;
  uint32_t width = 0, height = 0;
  host::pipeline::EventDepthSettings sweep;
};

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
  const EventInput in = read_event_window(o.data, o.format, o.width, o.height, o.t0, o.t1);
  const fs::path calib = o.calib.empty() ? in.file.parent_path() / "calib.txt" : o.calib;
  const host::CameraModel model = host::read_ecd_calibration(calib, in.sensor);
  const host::PinholeIntrinsics& k = model.intrinsics();
  const host::PinholeCamera camera{float(k.fx), float(k.fy), float(k.cx), float(k.cy), in.sensor.width, in.sensor.height};
  const host::Trajectory trajectory = host::read_tum(o.trajectory);
  if (trajectory.empty()) host::throw_in_file(o.trajectory, "holds no poses");
  const double reference = o.reference_time.value_or(o.t0);
  for (double t : {o.t0, o.t1, reference})
    if (t < trajectory.start_time() || t > trajectory.end_time())
      throw InputError(fmt::format("{}: time {} s is outside the trajectory's span [{}, {}] s", o.trajectory.string(),
                                   t, trajectory.start_time(), trajectory.end_time()));
  // TUM files hold camera-to-world; the sweep takes world-to-camera.
  auto world_to_camera = [&](double t) {
    return trajectory.pose_at(t, host::OutOfRange::Clamp).inverse(Eigen::Isometry);
  };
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
      "view uniform in inverse depth; a pixel keeps the depth of most votes where it stands out (README,\n"
      "'Depth from events'). --out gets camera z per pixel, 0 where none was kept (EXR keeps the values).\n"
      "With --groundtruth-depth (e.g. a frame of the simulator's depth.txt) the errors are printed.");
  command->add_option("--data", o->data, "Event data (as for run)")->required();
  command->add_option("--format", o->format, "Event layout (default: detected)");
  command->add_option("--trajectory", o->trajectory, "TUM trajectory, camera-to-world")->required()->check(CLI::ExistingFile);
  command->add_option("--calib", o->calib, "ECD calib.txt (default: beside the events)");
  command->add_option("--t0", o->t0, "Start of the events, seconds")->required();
  command->add_option("--t1", o->t1, "End of the events, seconds")->required();
  command->add_option("--reference-time", o->reference_time, "Time of the view whose depth is swept (default: t0)");
  command->add_option("--width", o->width, "Sensor width (default: from an images.txt frame)");
  command->add_option("--height", o->height, "Sensor height");
  command->add_option("--planes", o->sweep.planes, "Depth planes")->capture_default_str()->check(CLI::Range(2u, 4096u));
  command->add_option("--depth-min", o->sweep.depth_min, "Nearest plane")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--depth-max", o->sweep.depth_max, "Farthest plane")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--out", o->out, "Depth image (.exr keeps metres; .png is scaled)")->required();
  command->add_option("--groundtruth-depth", o->groundtruth, "Depth image to compare with")->check(CLI::ExistingFile);
  command->callback([o] {
    if (!(o->sweep.depth_max > o->sweep.depth_min))
      throw InputError(fmt::format("--depth-max ({}) must be greater than --depth-min ({})", o->sweep.depth_max,
                                   o->sweep.depth_min));
    run_depth(*o);
  });
}

}  // namespace e2egs::tools
