// e2egs edges: the temporal-coherence edge map M of a time range, with M_raw and the per-patch
// scores beside it for inspection.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/edges/edge_drawing.hpp"
#include "host/edges/edge_gaussians_2d.hpp"
#include "host/edges/edge_init.hpp"
#include "host/edges/edge_map.hpp"
#include "host/events/dataset.hpp"
#include "host/gpu/edge_maps.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "tools/commands.hpp"
#include "tools/edge_options.hpp"
#include "tools/edge_windows.hpp"
#include "tools/event_input.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <memory>
#include <numbers>

namespace e2egs::tools {
namespace {

struct EdgesOptions {
  EventWindowOptions window;
  std::filesystem::path out;
  float contrast = 0.2f;
  EdgeMapOptions edge;
  bool cpu = false;
  bool init_images = false;
  host::EdgeInitParams init;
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

std::filesystem::path beside(const std::filesystem::path& out, const std::string& suffix,
                             const std::string& extension = "") {
  return out.parent_path() / (out.stem().string() + suffix + (extension.empty() ? out.extension().string() : extension));
}

const char* const kInitPictures[] = {"_points", "_quadtree", "_gaussians"};

// The edge-guided initialisation's 2D stages on M, drawn over the summed event map (PNG whatever
// OUT's extension: these are pictures, not data).
void write_init_images(const EdgesOptions& o, host::SensorSize sensor, const WindowMaps& maps, const host::ScalarMap& m) {
  const host::EdgeInitParams& p = o.init;
  const std::vector<host::EdgePoint> points =
      host::estimate_edge_normals(host::edge_pixels(m, p.edge_threshold), p.neighbours);
  const host::QuadtreeParams quadtree{p.tile_size, p.angle_threshold_deg * std::numbers::pi / 180.0, p.max_depth};
  const std::vector<host::EdgeGaussian2D> gaussians = host::fit_edge_gaussians(points, sensor.width, sensor.height, quadtree);
  std::vector<float> sum(size_t{sensor.width} * sensor.height, 0.0f);
  for (const auto& e : maps.maps)
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += e[i];
  const uint32_t scale = host::inspection_scale(sensor);
  const host::Canvas background = host::event_map_canvas(sensor, sum, scale);
  host::Canvas pictures[3] = {background, background, background};
  host::draw_edge_points(pictures[0], points);
  host::draw_quadtree(pictures[1], points, gaussians, p.tile_size);
  host::draw_edge_gaussians(pictures[2], gaussians);
  for (int i = 0; i < 3; ++i)
    host::write_image(beside(o.out, kInitPictures[i], ".png"), pictures[i].width, pictures[i].height, 3, pictures[i].rgb);
  std::vector<size_t> per_level(p.max_depth + 1, 0);
  for (const auto& g : gaussians) ++per_level[std::min<size_t>(g.level, p.max_depth)];
  fmt::print("edge-guided init: {} edge points (M > {}), {} 2D edge Gaussians (per quadtree level: {}); wrote {}, {}, "
             "{} ({}x{}, {}x the sensor)\n",
             points.size(), p.edge_threshold, gaussians.size(), fmt::join(per_level, " "),
             beside(o.out, kInitPictures[0], ".png").string(), beside(o.out, kInitPictures[1], ".png").string(),
             beside(o.out, kInitPictures[2], ".png").string(), pictures[0].width, pictures[0].height, scale);
}

void run_edges(EdgesOptions o) {
  using host::InputError;
  const host::EdgeMapParams params = o.edge.resolved();
  for (const auto& path : {o.out, beside(o.out, "_raw"), beside(o.out, "_scores")}) host::check_writable(path);
  if (o.init_images)
    for (const char* suffix : kInitPictures) host::check_writable(beside(o.out, suffix, ".png"));

  const EventInput input = read_event_window(o.window);
  const host::EventStream& events = input.events;
  const host::SensorSize* sensor = &input.sensor;
  if (params.patch_size > std::min(sensor->width, sensor->height))
    throw InputError(fmt::format("--patch-size {} exceeds the {}x{} sensor of {}: a patch must fit in the image",
                                 params.patch_size, sensor->width, sensor->height, o.window.data.string()));

  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const host::DeviceEvents device_events(context, events);
  const WindowMaps maps = accumulate_windows(context, cache, events, device_events, o.window.t0, o.window.t1,
                                             params.windows, {o.contrast, o.contrast});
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
             maps.events, params.windows, o.window.t0, o.window.t1, result.edge_patches, result.patches.size(),
             result.tau, o.out.string(), beside(o.out, "_raw").string(), beside(o.out, "_scores").string());
  if (o.init_images) write_init_images(o, *sensor, maps, result.map);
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
  add_event_window_options(*command, o->window);
  command->add_option("--out", o->out, "Output image (.png or .exr)")->required();
  command->add_option("--contrast", o->contrast, "Contrast threshold C of the event maps")
      ->capture_default_str()
      ->check(positive_number());
  add_edge_map_options(*command, o->edge);
  command->add_flag("--cpu", o->cpu, "Use the double-precision CPU reference instead of the GPU kernels");
  command->add_flag("--init-images", o->init_images,
                    "Also write OUT_points.png (edge points, normals), OUT_quadtree.png (tiles) and OUT_gaussians.png "
                    "(2D edge Gaussians, 2-sigma ellipses) of the edge-guided initialisation over the event map");
  auto* init = command->add_option_group("edge-guided initialisation (with --init-images; host/edges/edge_init.hpp)");
  init->add_option("--edge-threshold", o->init.edge_threshold, "Edge point: M > this")
      ->capture_default_str()
      ->check(number_in(0, 1, Ends::OpenAbove));
  init->add_option("--neighbours", o->init.neighbours, "k of the PCA normals")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  init->add_option("--tile-size", o->init.tile_size, "s, quadtree top tiles, pixels")->capture_default_str()->check(CLI::Range(1, 4096));
  init->add_option("--angle-threshold", o->init.angle_threshold_deg, "theta, degrees")
      ->capture_default_str()
      ->check(number_in(0, 180, Ends::OpenBelow));
  init->add_option("--max-depth", o->init.max_depth, "D, quadtree depth")
      ->capture_default_str()
      ->check(CLI::Range(0, 12));
  add_device_options(*command, o->device);
  command->callback([o] { run_edges(*o); });
}

}  // namespace e2egs::tools
