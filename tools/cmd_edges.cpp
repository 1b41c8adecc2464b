// e2egs edges: the temporal-coherence edge map M of a time range, with M_raw and the per-patch
// scores beside it for inspection.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/edges/edge_map.hpp"
#include "host/events/dataset.hpp"
#include "host/gpu/edge_maps.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "tools/commands.hpp"
#include "tools/edge_options.hpp"
#include "tools/edge_windows.hpp"
#include "tools/event_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <memory>

namespace e2egs::tools {
namespace {

struct EdgesOptions {
  std::filesystem::path data, out;
  std::string format;
  double t0 = 0, t1 = 0;
  float contrast = 0.2f;
  uint32_t width = 0, height = 0;
  EdgeMapOptions edge;
  bool cpu = false;
  DeviceOptions device;
};

// PNG: values scaled by their maximum into [0, 1]; EXR: raw values.
void write_scalar(const std::filesystem::path& path, uint32_t width, uint32_t height, const std::vector<double>& values) {
  std::vector<float> pixels(values.begin(), values.end());
  if (!host::is_float_format(path)) {
    const float max = pixels.empty() ? 0.0f : *std::max_element(pixels.begin(), pixels.end());
    if (max > 0)
      for (float& v : pixels) v /= max;
  }
  host::write_image(path, width, height, 1, pixels);
}

std::filesystem::path beside(const std::filesystem::path& out, const std::string& suffix) {
  return out.parent_path() / (out.stem().string() + suffix + out.extension().string());
}

void run_edges(EdgesOptions o) {
  using host::InputError;
  const host::EdgeMapParams params = o.edge.resolved();
  for (const auto& path : {o.out, beside(o.out, "_raw"), beside(o.out, "_scores")}) host::check_writable(path);

  const EventInput input = read_event_window(o.data, o.format, o.width, o.height, o.t0, o.t1);
  const host::EventStream& events = input.events;
  const host::SensorSize* sensor = &input.sensor;

  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const host::DeviceEvents device_events(context, events);
  const WindowMaps maps = accumulate_windows(context, cache, events, device_events, o.t0, o.t1, params.windows,
                                             {o.contrast, o.contrast});
  host::EdgeMapResult result;
  if (o.cpu) {
    result = host::compute_edge_map(*sensor, maps.maps, params);
  } else {
    std::vector<float> flat;
    for (const auto& m : maps.maps) flat.insert(flat.end(), m.begin(), m.end());
    engine::Buffer device_maps = engine::device_buffer<float>(context, flat.size(), "edge input maps");
    engine::upload(context, device_maps, flat);
    host::EdgeMapBuffers buffers(context, *sensor, params);
    engine::Profiler profiler;
    result = host::EdgeMapKernels(cache).compute(device_maps, buffers, o.device.profile ? &profiler : nullptr);
    if (o.device.profile) fmt::print("{}", profiler.report());
  }

  // Per-pixel view of the patch scores: the largest score of the patches covering each pixel.
  host::ScalarMap scores(sensor->width, sensor->height, 0.0);
  for (const host::EdgePatch& p : result.patches)
    for (uint32_t y = p.y; y < p.y + result.patch_size; ++y)
      for (uint32_t x = p.x; x < p.x + result.patch_size; ++x) scores.at(x, y) = std::max(scores.at(x, y), p.score);

  write_scalar(o.out, sensor->width, sensor->height, result.map.values);
  write_scalar(beside(o.out, "_raw"), sensor->width, sensor->height, result.raw.values);
  write_scalar(beside(o.out, "_scores"), sensor->width, sensor->height, scores.values);
  fmt::print("edge map of {} events in {} windows over [{}, {}) s: {} of {} patches above tau = {:.4g}; wrote {}, "
             "{}, {}\n",
             maps.events, params.windows, o.t0, o.t1, result.edge_patches, result.patches.size(), result.tau,
             o.out.string(), beside(o.out, "_raw").string(), beside(o.out, "_scores").string());
}

}  // namespace

void register_edges(CLI::App& app) {
  auto o = std::make_shared<EdgesOptions>();
  auto* command = app.add_subcommand("edges", "Edge map from patch-based temporal coherence of event maps (paper Sec. 3.2)");
  command->footer(
      "Splits [t0, t1) into --windows equal event maps. Writes OUT (M in [0, 1]), OUT_raw (M_raw) and\n"
      "OUT_scores (per pixel, the largest score of the patches covering it). PNG: scaled to the maximum;\n"
      "EXR: raw values. Parameters and their defaults: host/edges/edge_map.hpp. GPU kernels by default\n"
      "(shaders/edges/), tested against the CPU reference that --cpu runs.");
  command->add_option("--data", o->data, "Event data (any supported layout)")->required()->check(CLI::ExistingPath);
  command->add_option("--format", o->format, "ecd, tum-vie or replica (default: detected)");
  command->add_option("--t0", o->t0, "Start, seconds")->required();
  command->add_option("--t1", o->t1, "End, seconds")->required();
  command->add_option("--out", o->out, "Output image (.png or .exr)")->required();
  command->add_option("--contrast", o->contrast, "Contrast threshold C of the event maps")->capture_default_str();
  command->add_option("--width", o->width, "Sensor width (default: from an images.txt frame)");
  command->add_option("--height", o->height, "Sensor height");
  add_edge_map_options(*command, o->edge);
  command->add_flag("--cpu", o->cpu, "Use the double-precision CPU reference instead of the GPU kernels");
  add_device_options(*command, o->device);
  command->callback([o] { run_edges(*o); });
}

}  // namespace e2egs::tools
