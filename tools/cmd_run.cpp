// e2egs run: the pose-free reconstruction of an event dataset (host/pipeline/), with progress,
// Ctrl-C that saves the state reached, and the outputs of host/pipeline/run_outputs.hpp.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/camera/calibration_io.hpp"
#include "host/camera/undistortion.hpp"
#include "host/events/dataset.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/eval/frame_list.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/config.hpp"
#include "host/pipeline/reconstruction.hpp"
#include "host/pipeline/run_outputs.hpp"
#include "tools/commands.hpp"
#include "tools/event_input.hpp"
#include "tools/interrupt.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

namespace e2egs::tools {
namespace {

namespace fs = std::filesystem;

struct RunOptions {
  fs::path data, out, config, calib, groundtruth, frames;
  std::string preset, format;
  std::string groundtruth_format = "auto";
  size_t camera_index = 2;
  std::optional<uint64_t> seed;
  std::optional<uint32_t> dump_every;
  std::optional<double> t0, t1;  // only the events of [t0, t1)
  std::vector<std::string> sets;
  uint32_t width = 0, height = 0;
  bool force = false, quiet = false;
  DeviceOptions device;
};

// The data a run needs, found beside the events the way the simulator and the ECD write them.
struct Dataset {
  host::EventStream events;
  host::PinholeCamera camera;
  std::optional<host::Trajectory> groundtruth;
  fs::path frame_list;
  fs::path depth_list;  // depth.txt beside the events (the simulator's), for init.groundtruth_depth
};

fs::path beside(const fs::path& data, const char* name) {
  const fs::path folder = fs::is_directory(data) ? data : data.parent_path();
  return folder / name;
}

// The camera: an ECD calib.txt (radtan) or a TUM-VIE calibration JSON (Basalt layout, Kannala-Brandt
// "kb4" or pinhole; camera --camera-index), and for the JSON the camera-to-IMU extrinsics that the
// mocap ground truth needs.
struct Calibration {
  host::CameraModel model = host::CameraModel::pinhole({1, 1, 0, 0, 1, 1});
  std::optional<Eigen::Isometry3d> T_imu_camera;
};

bool is_json(const fs::path& p) { return p.extension() == ".json"; }

Calibration read_calibration(const fs::path& calib, const RunOptions& o, std::optional<host::SensorSize>& sensor) {
  if (!fs::exists(calib))
    throw host::InputError(fmt::format("{}: no calibration (pass --calib: an ECD calib.txt or a TUM-VIE calibration "
                                       "JSON)",
                                       calib.string()));
  Calibration c;
  if (is_json(calib)) {
    const host::TumVieCamera camera = host::read_tum_vie_calibration(calib, o.camera_index);
    const host::PinholeIntrinsics& k = camera.camera.intrinsics();
    if (sensor && (sensor->width != k.width || sensor->height != k.height))
      throw host::InputError(fmt::format("{}: camera {} is {}x{}, the sensor given is {}x{}", calib.string(),
                                         o.camera_index, k.width, k.height, sensor->width, sensor->height));
    sensor = host::SensorSize{k.width, k.height};
    c.model = camera.camera;
    c.T_imu_camera = camera.T_imu_camera;
    return c;
  }
  if (!sensor) throw std::logic_error("read_calibration: the sensor size must be known for calib.txt");
  c.model = host::read_ecd_calibration(calib, *sensor);
  return c;
}

// The number of fields on the first data line (the Replica matrices have 16, TUM lines 8).
size_t first_line_fields(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    size_t n = 0;
    for (std::string f; fields >> f;) ++n;
    if (n > 0) return n;
  }
  return 0;
}

std::optional<host::Trajectory> read_groundtruth(const RunOptions& o, const Calibration& calib) {
  fs::path gt = o.groundtruth;
  if (gt.empty()) {
    if (fs::exists(beside(o.data, "groundtruth.txt"))) gt = beside(o.data, "groundtruth.txt");
    else if (fs::exists(beside(o.data, "traj.txt"))) gt = beside(o.data, "traj.txt");
    else return std::nullopt;
  } else if (!fs::exists(gt)) {
    throw host::InputError(fmt::format("{}: no such ground-truth file", gt.string()));
  }
  std::string format = o.groundtruth_format;
  if (format == "auto") format = first_line_fields(gt) == 16 ? "replica" : "tum";
  if (format == "replica") {
    const fs::path times = gt.parent_path() / "poses_ts.txt";
    if (!fs::exists(times))
      throw host::InputError(fmt::format("{}: the Replica pose times poses_ts.txt are not beside it", gt.string()));
    return host::read_pose_matrices(gt, times);
  }
  if (format == "tumvie-mocap") {
    if (!calib.T_imu_camera)
      throw host::InputError(fmt::format("{}: the mocap ground truth needs the IMU-to-camera extrinsics of a TUM-VIE "
                                         "calibration JSON (--calib)",
                                         gt.string()));
    return host::read_tumvie_mocap(gt, *calib.T_imu_camera);
  }
  return host::read_tum(gt);
}

Dataset read_dataset(const RunOptions& o) {
  Dataset d;
  const host::EventFormat format = o.format.empty() ? host::detect_event_format(o.data) : host::parse_event_format(o.format);
  std::optional<host::SensorSize> sensor;
  if (o.width > 0) sensor = host::SensorSize{o.width, o.height};
  else sensor = host::ecd_sensor_size(beside(o.data, "."));
  const fs::path calib_path = o.calib.empty() ? beside(o.data, "calib.txt") : o.calib;
  if (!sensor && !is_json(calib_path))
    throw host::InputError(fmt::format("{}: sensor size unknown: pass --width and --height (no frame listed in an "
                                       "images.txt beside the events, no calibration JSON)",
                                       o.data.string()));
  const Calibration calib = read_calibration(calib_path, o, sensor);
  std::optional<host::TimeWindow> window;
  if (o.t0 || o.t1) {
    window = host::TimeWindow{o.t0.value_or(-INFINITY), o.t1.value_or(INFINITY)};
    check_time_window(window->t0, window->t1);
  }
  d.events = host::read_events(o.data, format, sensor, window);
  if (d.events.size() < 2)
    throw host::InputError(fmt::format("{}: fewer than two events{}", host::event_file(o.data, format).string(),
                                       window ? fmt::format(" in [{}, {}) s", window->t0, window->t1) : ""));

  const host::PinholeIntrinsics& k = calib.model.intrinsics();
  bool distorted = false;
  for (double c : calib.model.coefficients()) distorted = distorted || c != 0.0;
  if (distorted) {
    // Events are moved to the pinhole camera of the same intrinsics; those that leave it are dropped.
    host::undistort_events(d.events, host::build_undistortion_map(calib.model, k));
  }
  d.camera = {float(k.fx), float(k.fy), float(k.cx), float(k.cy), sensor->width, sensor->height};

  d.groundtruth = read_groundtruth(o, calib);
  const fs::path frames = o.frames.empty() ? beside(o.data, "images.txt") : o.frames;
  if (fs::exists(frames)) d.frame_list = frames;
  if (const fs::path depths = beside(o.data, "depth.txt"); fs::exists(depths)) d.depth_list = depths;
  // Read now so that a malformed list fails with its file and line before the run, not after it.
  for (const fs::path& list : {d.frame_list, d.depth_list})
    if (!list.empty()) host::read_frame_list(list);
  return d;
}

// The depth frame nearest the first event, for the diagnostic init.groundtruth_depth.
host::pipeline::DepthImage read_first_depth(const Dataset& d) {
  const std::vector<host::ListedFrame> frames = host::read_frame_list(d.depth_list);
  if (frames.empty()) throw host::InputError(fmt::format("{}: lists no depth frame", d.depth_list.string()));
  const double t0 = d.events.t.front();
  const auto nearest = std::min_element(frames.begin(), frames.end(), [&](const auto& a, const auto& b) {
    return std::abs(a.t - t0) < std::abs(b.t - t0);
  });
  const host::Image image = host::read_image(nearest->path);
  if (image.size.width != d.camera.width || image.size.height != d.camera.height || image.size.channels != 1)
    throw host::InputError(fmt::format("{}:{}: {} is {}x{} with {} channels; expected {}x{}, one channel",
                                       d.depth_list.string(), nearest->line, nearest->path.string(),
                                       image.size.width, image.size.height, image.size.channels, d.camera.width,
                                       d.camera.height));
  return {image.size.width, image.size.height, image.pixels};
}

void prepare_output(const fs::path& out, bool force) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out)) throw host::InputError(fmt::format("{}: exists and is not a folder", out.string()));
    if (!fs::is_empty(out) && !force)
      throw host::InputError(fmt::format("{}: exists and is not empty (pass --force to write into it)", out.string()));
  }
  fs::create_directories(out, ec);
  if (ec) throw host::InputError(fmt::format("{}: cannot create: {}", out.string(), ec.message()));
}

int run(const RunOptions& o) {
  const auto overrides = host::pipeline::parse_set_arguments(o.sets);
  host::pipeline::Config config = !o.config.empty() ? host::pipeline::load_config(o.config, overrides)
                                   : !o.preset.empty() ? host::pipeline::preset_config(o.preset, overrides)
                                                       : host::pipeline::parse_config("", "defaults", overrides);
  if (o.seed) config.run.seed = *o.seed;
  if (o.dump_every) config.run.dump_every = *o.dump_every;
  Dataset data = read_dataset(o);
  host::pipeline::check_fits_sensor(config, data.camera.width, data.camera.height);
  // The device and the model's buffers before the output folder, so that a missing device or one too
  // small for the model leaves no folder behind that the next attempt would need --force for.
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  host::pipeline::Reconstruction reconstruction(context, cache, config, data.events, data.camera, data.groundtruth);
  if (config.init.groundtruth_depth && !data.depth_list.empty()) reconstruction.set_groundtruth_depth(read_first_depth(data));
  prepare_output(o.out, o.force);
  reconstruction.set_dump_folder(o.out / "dumps");
  engine::Profiler profiler;
  if (o.device.profile) reconstruction.set_profiler(&profiler);

  std::ofstream log(o.out / "log.txt");
  auto note = [&](const std::string& line) {
    log << line << "\n";
    log.flush();
  };
  auto warn = [&](const std::string& message) {
    note("warning: " + message);
    std::fprintf(stderr, "%se2egs run: warning: %s\n", o.quiet ? "" : "\n", message.c_str());
  };
  note(fmt::format("e2egs run: {} events in [{:.6f}, {:.6f}] s, {}x{}, {} chunks, device {}", data.events.size(),
                   data.events.t.front(), data.events.t.back(), data.camera.width, data.camera.height,
                   reconstruction.boundaries().size() - 1, context.info().name));
  install_interrupt_handler();

  const auto start = std::chrono::steady_clock::now();
  host::pipeline::RunContext run_context;
  run_context.device = context.info().name;
  run_context.data = o.data.string();
  run_context.groundtruth = data.groundtruth;
  run_context.frame_list = data.frame_list;
  run_context.depth_list = data.depth_list;
  int status = 0;
  try {
    reconstruction.run(
        [] { return interrupted(); },
        [&](const host::pipeline::Progress& p) {
          const std::string line =
              fmt::format("{:<8} chunk {:>4}/{:<4} it {:>5}/{:<5} loss {:.5g}  {:.2f} M ev/s  {} Gaussians  ETA {}",
                          p.stage, p.chunk + 1, p.chunks, p.iteration, p.iterations, p.loss, p.events_per_second * 1e-6,
                          p.gaussians, p.eta_seconds < 0 ? std::string("--") : fmt::format("{:.0f} s", p.eta_seconds));
          note(line);
          if (!o.quiet) std::fprintf(stderr, "\r%s   ", line.c_str());
        },
        warn);
  } catch (const host::pipeline::Interrupted&) {
    run_context.status = "interrupted";
    status = 128 + (interrupt_signal() != 0 ? interrupt_signal() : SIGINT);
  } catch (const host::pipeline::DivergenceError& e) {
    run_context.status = std::string("diverged: ") + e.what();
    std::fprintf(stderr, "\ne2egs run: error: %s\n", e.what());
    status = 3;
  } catch (const std::exception& e) {
    // Printed by main; the log says it too, so that a folder of a failed run tells why.
    note(fmt::format("error: {}", e.what()));
    if (!o.quiet) std::fprintf(stderr, "\n");
    throw;
  }
  if (!o.quiet) std::fprintf(stderr, "\n");
  if (const auto& motion = reconstruction.initial_motion()) {
    const double chunk = reconstruction.boundaries()[1] - reconstruction.boundaries()[0];
    note(fmt::format("init.motion sweep: {} sweeps, focus {:.4f} (no motion {:.4f}); per chunk translation "
                     "[{:.5f} {:.5f} {:.5f}], rotation [{:.4f} {:.4f} {:.4f}] deg",
                     motion->evaluations, motion->focus, motion->still_focus, chunk * motion->twist[0],
                     chunk * motion->twist[1], chunk * motion->twist[2], chunk * motion->twist[3] * 180 / M_PI,
                     chunk * motion->twist[4] * 180 / M_PI, chunk * motion->twist[5] * 180 / M_PI));
  }
  for (const auto& w : reconstruction.window_depths())
    note(fmt::format("mapping.event_depth_chunks: sweep of [{:.3f}, {:.3f}) s before chunk {}'s bundle adjustment "
                     "kept {} pixels, moved {} Gaussians",
                     w.t0, w.t1, w.last_chunk, w.pixels_kept, w.moved));
  for (const auto& r : reconstruction.roll_sweeps())
    note(fmt::format("mapping.roll_sweep_degrees: [{:.3f}, {:.3f}) s before chunk {}'s bundle adjustment rolled at "
                     "{:+.2f} degrees/s (focus {:.4f} -> {:.4f})",
                     r.t0, r.t1, r.last_chunk, r.rate * 180.0 / M_PI, r.focus_before, r.focus));
  if (const auto& insertions = reconstruction.insertions(); !insertions.empty()) {
    uint64_t added = 0, full = 0;
    for (const auto& i : insertions) added += i.added, full += i.room == 0;
    note(fmt::format("mapping.new_gaussians: {} added over {} insertions{}", added, insertions.size(),
                     full == 0 ? std::string()
                               : fmt::format("; {} found the model full (densify.max_gaussians reached; "
                                             "mapping.max_gaussians keeps room for them)",
                                             full)));
  }
  run_context.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  host::pipeline::write_state(o.out, reconstruction, config);
  if (status == 0) {
    const std::string metrics = host::pipeline::write_evaluation(o.out, reconstruction, config, run_context);
    fmt::print("{}\n", metrics);
  }
  if (o.device.profile) {
    // To stderr and the log: stdout holds metrics.json for whoever reads it.
    const std::string report = fmt::format("GPU time of the stages' iterations ({:.1f} s of wall time in all):\n{}",
                                           run_context.wall_seconds, profiler.report());
    note(report);
    std::fprintf(stderr, "%s", report.c_str());
  }
  note(fmt::format("{} after {:.1f} s; outputs in {}", run_context.status, run_context.wall_seconds, o.out.string()));
  if (run_context.status == "interrupted")
    std::fprintf(stderr, "e2egs run: interrupted; the state reached is saved in %s\n", o.out.c_str());
  return status;
}

}  // namespace

void register_run(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* command = app.add_subcommand("run", "Reconstruct a scene and the camera trajectory from events alone");
  command->footer(
      "Writes DIR/: trajectory.txt (TUM, camera-to-world), gaussians.ply (3DGS), config.toml, log.txt,\n"
      "renders/ (at the ground-truth frame times; the map's depth too at those of a depth.txt beside\n"
      "the events), dumps/ (--dump-every), metrics.json, report.html.\n"
      "Beside the events it reads calib.txt, and when present groundtruth.txt (or the Replica traj.txt with\n"
      "poses_ts.txt), images.txt and depth.txt.");
  command->add_option("--data", o->data, "Event data: a dataset folder or an event file")->required();
  command->add_option("--out", o->out, "Output folder")->required();
  command->add_option("--config", o->config, "TOML configuration (docs/config.md)")->check(CLI::ExistingFile);
  command->add_option("--preset", o->preset, "tiny, replica or tum-vie");
  command->add_option("--set", o->sets, "Override a key, e.g. --set init.mode=random (repeatable)");
  command->add_option("--seed", o->seed, "Random seed (run.seed)")->check(unsigned_64bit());
  command->add_option("--dump-every", o->dump_every, "Write inspection images every N iterations (run.dump_every)");
  command->add_option("--format", o->format, "Event format (default: detected)");
  command->add_option("--calib", o->calib,
                      "Calibration: an ECD calib.txt or a TUM-VIE calibration JSON (default: calib.txt beside the events)");
  command->add_option("--camera-index", o->camera_index, "Camera of a TUM-VIE calibration JSON (2: left event camera)")
      ->check(unsigned_64bit());
  command->add_option("--groundtruth", o->groundtruth,
                      "Ground truth (default: groundtruth.txt, else traj.txt, beside the events)");
  command->add_option("--groundtruth-format", o->groundtruth_format,
                      "auto (16 numbers a line: Replica traj.txt, else TUM), tum, replica (traj.txt with poses_ts.txt "
                      "beside), tumvie-mocap (microseconds, IMU poses; needs the calibration JSON)")
      ->check(CLI::IsMember({"auto", "tum", "replica", "tumvie-mocap"}));
  command->add_option("--frames", o->frames, "Ground-truth frames list (default: images.txt beside)");
  command->add_option("--t0", o->t0, "Reconstruct only the events from this time on, seconds (default: the first)");
  command->add_option("--t1", o->t1, "... and before this time, seconds (default: past the last)");
  add_size_options(*command, o->width, o->height, "Sensor", "the first frame of an images.txt beside the events");
  command->add_flag("--force", o->force, "Write into an existing, non-empty output folder");
  command->add_flag("--quiet", o->quiet, "No progress line");
  add_device_options(*command, o->device);
  command->callback([o] {
    const int status = run(*o);
    if (status != 0) throw CLI::RuntimeError(status);
  });
}

}  // namespace e2egs::tools
