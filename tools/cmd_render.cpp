// e2egs render: images of a 3DGS PLY seen along a camera trajectory, in the layout that
// `e2egs eval --renders` reads (render_*.png with an images.txt beside them).

#include "engine/buffer.hpp"
#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/camera/calibration_io.hpp"
#include "host/eval/frame_list.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/io/gaussian_ply.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/io/staged_folder.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

namespace e2egs::tools {
namespace {

namespace fs = std::filesystem;
using host::InputError;

// Far beyond any event sensor; keeps a typo from asking the GPU for gigabytes of image planes.
constexpr uint32_t kMaxImageSide = 16384;

struct RenderOptions {
  fs::path ply, trajectory, calib, out, times;
  uint32_t width = 0, height = 0;
  bool at_poses = false;
  float background = 0.0f;
  bool depth = false, force = false, quiet = false;
  DeviceOptions device;
};

host::SensorSize image_size(const RenderOptions& o) {
  if (o.width > kMaxImageSide || o.height > kMaxImageSide)
    throw InputError(fmt::format("--width and --height must be at most {}, got {}x{}", kMaxImageSide, o.width, o.height));
  if (o.width > 0) return {o.width, o.height};
  const fs::path folder = o.calib.parent_path().empty() ? "." : o.calib.parent_path();
  if (const std::optional<host::SensorSize> size = host::ecd_sensor_size(folder)) return *size;
  throw InputError(fmt::format("{}: image size unknown: pass --width and --height (no frame listed in an "
                               "images.txt beside it)",
                               o.calib.string()));
}

// The times to render: the trajectory's own, or those of a frame list that the trajectory spans.
// Times outside its span are skipped rather than clamped: a clamped pose would be a view from
// somewhere the camera was not at that time, and eval would score it against that time's frame.
struct RenderTimes {
  std::vector<double> times;
  size_t listed = 0, skipped = 0;
};
RenderTimes render_times(const RenderOptions& o, const host::Trajectory& trajectory) {
  RenderTimes r;
  if (o.times.empty()) {
    r.times = trajectory.times();
    r.listed = r.times.size();
    return r;
  }
  const std::vector<host::ListedFrame> frames = host::read_frame_list(o.times);
  if (frames.empty()) host::throw_in_file(o.times, "lists no frames");
  r.listed = frames.size();
  for (const host::ListedFrame& f : frames) {
    if (f.t >= trajectory.start_time() && f.t <= trajectory.end_time()) r.times.push_back(f.t);
    else ++r.skipped;
  }
  if (r.times.empty())
    host::throw_in_file(o.times, fmt::format("none of its {} times lies within the span of {} [{:.9f}, {:.9f}] s",
                                             r.listed, o.trajectory.string(), trajectory.start_time(),
                                             trajectory.end_time()));
  return r;
}

// Removing the output folder with --force must never take an input with it.
void check_inputs_outside(const RenderOptions& o) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(o.out, ec);
  if (ec) return;
  for (const fs::path& input : {o.ply, o.trajectory, o.calib, o.times}) {
    if (input.empty()) continue;
    const fs::path p = fs::weakly_canonical(input, ec);
    if (ec) continue;
    const auto [o_end, p_end] = std::mismatch(out.begin(), out.end(), p.begin(), p.end());
    if (o_end == out.end())
      throw InputError(fmt::format("--out {} holds the input {}: choose another folder", o.out.string(), input.string()));
  }
}

// Ends the carriage-return progress line however the loop ends, so that what follows (the
// summary, an error) starts on a line of its own; after Ctrl-C the handler's message has.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet) : quiet_(quiet) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() {
    if (!quiet_ && !interrupted()) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_;
};

void run_render(const RenderOptions& o) {
  const host::SensorSize size = image_size(o);
  const host::CameraModel model = host::read_ecd_calibration(o.calib, size);
  const host::Trajectory trajectory = host::read_tum(o.trajectory);
  if (trajectory.empty()) host::throw_in_file(o.trajectory, "holds no poses");
  const RenderTimes times = render_times(o, trajectory);
  const std::vector<shared::GaussianParams> gaussians = host::read_gaussian_ply(o.ply);
  if (gaussians.empty()) host::throw_in_file(o.ply, "holds no Gaussians");
  host::check_output_folder(o.out, o.force);
  check_inputs_outside(o);

  if (times.skipped > 0)
    std::fprintf(stderr, "warning: skipped %zu of the %zu times of %s: outside the trajectory's span [%.9f, %.9f] s\n",
                 times.skipped, times.listed, o.times.c_str(), trajectory.start_time(), trajectory.end_time());
  const auto coefficients = model.coefficients();
  if (std::any_of(coefficients.begin(), coefficients.end(), [](double c) { return c != 0; }))
    std::fprintf(stderr, "note: %s has %s distortion; renders are undistorted pinhole images\n", o.calib.c_str(),
                 host::model_name(model.model()));

  const host::PinholeIntrinsics& k = model.intrinsics();
  const host::PinholeCamera camera{static_cast<float>(k.fx), static_cast<float>(k.fy), static_cast<float>(k.cx),
                                   static_cast<float>(k.cy), size.width, size.height};
  const uint32_t count = static_cast<uint32_t>(gaussians.size());
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  engine::Profiler profiler;
  engine::Buffer buffer = engine::device_buffer<shared::GaussianParams>(context, count, "render gaussians");
  engine::upload(context, buffer, gaussians);
  host::SplatRenderer renderer(context, cache, camera, count);
  install_interrupt_handler();

  const auto start = std::chrono::steady_clock::now();
  const size_t n = times.times.size();
  host::write_folder_atomically(o.out, o.force, [&](const fs::path& staging) {
    std::vector<std::pair<double, std::string>> renders, depths;
    const ProgressLine progress(o.quiet);
    for (size_t i = 0; i < n; ++i) {
      if (interrupted()) throw InputError("interrupted: nothing written");
      const double t = times.times[i];
      if (!o.quiet) std::fprintf(stderr, "\rrender: frame %zu of %zu (t %.6f s)   ", i + 1, n, t);
      renderer.render(buffer, count, trajectory.pose_at(t).inverse(), o.background,
                      o.device.profile ? &profiler : nullptr);
      const host::SplatImages images = renderer.download_images();
      renders.emplace_back(t, fmt::format("render_{:06d}.png", i));
      host::write_image(staging / renders.back().second, size.width, size.height, 1, images.intensity);
      if (o.depth) {
        depths.emplace_back(t, fmt::format("depth_{:06d}.exr", i));
        host::write_image(staging / depths.back().second, size.width, size.height, 1, host::expected_depth(images));
      }
    }
    host::write_frame_list(staging / "images.txt", renders);
    if (o.depth) host::write_frame_list(staging / "depth.txt", depths);
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("wrote {}: {} render{}{} ({}x{}) of {} Gaussian{} over [{:.6f}, {:.6f}] s in {:.2f} s on {}\n",
             o.out.string(), n, n == 1 ? "" : "s", o.depth ? " with expected depth" : "", size.width, size.height,
             count, count == 1 ? "" : "s", times.times.front(), times.times.back(), seconds, context.info().name);
  if (o.device.profile) fmt::print("{}", profiler.report());
}

}  // namespace

void register_render(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* command = app.add_subcommand("render", "Render a 3DGS PLY along a camera trajectory");
  command->footer(
      "Writes DIR/render_000000.png ... (8-bit grayscale intensity, clamped to [0, 1]) and DIR/images.txt\n"
      "('timestamp file' lines, the ECD layout), which 'e2egs eval --renders DIR' reads; with --depth\n"
      "also DIR/depth_*.exr (expected depth: composited z over alpha, 0 where nothing was hit) and\n"
      "DIR/depth.txt. The camera is the pinhole part (fx fy cx cy) of the ECD calib.txt: renders are\n"
      "undistorted images, so compare them with undistorted frames. The trajectory is TUM,\n"
      "camera-to-world. Times: the trajectory's own (default, --at-poses), or those of an images.txt\n"
      "given to --times, at which the trajectory is interpolated; listed times outside its span are\n"
      "skipped with a warning, not clamped. The folder is written whole or not at all; Ctrl-C stops\n"
      "cleanly and writes nothing.");
  command->add_option("--ply", o->ply, "Gaussians: a 3DGS PLY (f_dc grayscale)")->required();
  command->add_option("--trajectory", o->trajectory, "Camera-to-world poses (TUM)")->required();
  command->add_option("--calib", o->calib, "ECD calib.txt (fx fy cx cy k1 k2 p1 p2 k3)")->required();
  command->add_option("--out", o->out, "Output folder")->required();
  add_size_options(*command, o->width, o->height, "Image", "the first frame of an images.txt beside --calib");
  auto* times = command->add_option("--times", o->times, "Render at the timestamps of this images.txt");
  command->add_flag("--at-poses", o->at_poses, "Render at the trajectory's own pose times (the default)")->excludes(times);
  command->add_option("--background", o->background, "Background intensity in [0, 1]")
      ->capture_default_str()
      ->check(number_in(0, 1));
  command->add_flag("--depth", o->depth, "Also write expected-depth EXR files");
  command->add_flag("--force", o->force, "Replace a non-empty output folder");
  command->add_flag("--quiet", o->quiet, "No progress line");
  add_device_options(*command, o->device);
  command->callback([o] { run_render(*o); });
}

}  // namespace e2egs::tools
