// e2egs bench edge-quality: precision, recall and F1 of the temporal-coherence edge map (the CPU
// reference; the GPU kernels are tested to make the same decisions) against two baselines, each
// thresholded by Otsu on its values and on their logs, on simulated data with ground truth, at
// three sensor-noise levels (and an optional stress level).

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/edges/edge_baselines.hpp"
#include "host/edges/edge_map.hpp"
#include "host/edges/edge_quality.hpp"
#include "host/sim/scene.hpp"
#include "host/sim/simulator.hpp"
#include "tools/commands.hpp"
#include "host/io/image_io.hpp"
#include "tools/edge_options.hpp"
#include "tools/edge_windows.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <optional>

namespace e2egs::tools {
namespace {

struct EdgeQualityOptions {
  std::filesystem::path scene;
  double duration = 0.8;
  double window_length = 0.01;
  uint32_t samples = 6;
  uint32_t tolerance = 2;
  std::optional<uint32_t> seed;
  double stress_rate = 0;
  std::filesystem::path dump;
  EdgeMapOptions edge;
  DeviceOptions device;
};

struct NoiseLevel {
  const char* name;
  std::vector<std::pair<std::string, std::string>> overrides;
};

// One RGB picture per method and sample for inspection: green = predicted and within the
// tolerance of GT, red = predicted far from GT, grey = GT with no prediction within the tolerance,
// dark green = GT found (a prediction within the tolerance, though not on the pixel itself).
void dump_mask(const std::filesystem::path& path, const host::BinaryMask& predicted, const host::BinaryMask& truth,
               uint32_t tolerance) {
  const host::BinaryMask near_truth = host::dilate(truth, tolerance), near_predicted = host::dilate(predicted, tolerance);
  std::vector<float> rgb(predicted.pixels() * 3, 0.0f);
  for (size_t i = 0; i < predicted.pixels(); ++i) {
    float* c = &rgb[3 * i];
    if (predicted.values[i]) {
      c[near_truth.values[i] ? 1 : 0] = 1.0f;
    } else if (truth.values[i] && !near_predicted.values[i]) {
      c[0] = c[1] = c[2] = 0.5f;
    } else if (truth.values[i]) {
      c[1] = 0.25f;
    }
  }
  host::write_image(path, predicted.width, predicted.height, 3, rgb);
}

// Micro-averaged over the sampled times: summed counts, then the ratios.
struct Tally {
  size_t predicted = 0, correct = 0, truth = 0, recalled = 0;
  void add(const host::EdgeScores& s) {
    predicted += s.predicted;
    correct += s.correct_predicted;
    truth += s.ground_truth;
    recalled += s.recalled_ground_truth;
  }
  double precision() const { return predicted ? double(correct) / predicted : 1.0; }
  double recall() const { return truth ? double(recalled) / truth : 1.0; }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
};

struct Method {
  const char* name;
  const char* file;  // --dump picture suffix
  Tally tally;
};

void dump_sample(const std::filesystem::path& stem, host::SensorSize size, const WindowMaps& maps,
                 const host::EdgeMapResult& edge_map, const host::sim::Frame& frame) {
  std::vector<float> sum(size_t{size.width} * size.height, 0.0f);
  for (const auto& m : maps.maps)
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += m[i];
  host::write_signed_map(stem.string() + "events.png", size.width, size.height, sum);
  const std::vector<float> raw(edge_map.raw.values.begin(), edge_map.raw.values.end());
  host::write_image(stem.string() + "raw.png", size.width, size.height, 1, raw);
  host::write_image(stem.string() + "frame.png", size.width, size.height, 1, frame.intensity);
}

void run_edge_quality(const EdgeQualityOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  std::vector<NoiseLevel> levels = {
      {"clean", {{"sensor.shot_noise_rate", "0"}, {"sensor.threshold_sigma", "0"}, {"sensor.leak_rate", "0"}}},
      {"moderate", {{"sensor.shot_noise_rate", "1"}, {"sensor.threshold_sigma", "0.03"}, {"sensor.leak_rate", "0.1"}}},
      {"noisy", {{"sensor.shot_noise_rate", "5"}, {"sensor.threshold_sigma", "0.05"}, {"sensor.leak_rate", "0.1"}}},
  };
  if (o.stress_rate > 0)
    levels.push_back({"stress", {{"sensor.shot_noise_rate", fmt::format("{}", o.stress_rate)},
                                 {"sensor.threshold_sigma", "0.05"},
                                 {"sensor.leak_rate", "0.1"}}});
  const host::EdgeMapParams params = o.edge.resolved();
  if (!o.dump.empty()) std::filesystem::create_directories(o.dump);
  fmt::print("scene {}, {} windows of {} s, {} sample times in [{}, {}] s, tolerance {} px, device {}\n",
             o.scene.string(), params.windows, o.window_length, o.samples, params.windows * o.window_length, o.duration,
             o.tolerance, context.info().name);
  fmt::print("| noise | method | precision | recall | F1 |\n|---|---|---|---|---|\n");
  for (const NoiseLevel& level : levels) {
    auto overrides = level.overrides;
    overrides.emplace_back("duration", fmt::format("{}", o.duration));
    host::sim::Scene scene = host::sim::load_scene(o.scene, overrides);
    if (o.seed) scene.seed = *o.seed;
    host::sim::Simulator simulator(context, cache, scene);
    const host::EventStream events = simulator.run();
    const host::DeviceEvents device_events(context, events);
    const host::SensorSize size{scene.width, scene.height};
    const host::Contrast contrast{float(scene.sensor.contrast_positive), float(scene.sensor.contrast_negative)};
    using host::BaselineThreshold;
    std::vector<Method> methods = {{"temporal coherence (ours)", "ours", {}},
                                   {"event count + Otsu", "count", {}},
                                   {"event count + Otsu on log", "count_log", {}},
                                   {"smoothed abs(E) + Otsu", "smoothed", {}},
                                   {"smoothed abs(E) + Otsu on log", "smoothed_log", {}}};
    size_t truth_pixels = 0;
    const double span = params.windows * o.window_length;
    for (uint32_t k = 0; k < o.samples; ++k) {
      const double t_end = span + (o.duration - span) * (k + 1) / o.samples;
      const WindowMaps maps = accumulate_windows(context, cache, events, device_events, t_end - span, t_end,
                                                 params.windows, contrast);
      // Ground truth at the middle of the windows' span: the edges swept over it lie around it.
      const host::sim::Frame frame = simulator.render(t_end - span / 2);
      const host::BinaryMask truth = host::ground_truth_edges(size.width, size.height, frame.depth, frame.intensity);
      truth_pixels += truth.count();
      const host::EdgeMapResult edge_map = host::compute_edge_map(size, maps.maps, params);
      const host::BinaryMask masks[] = {
          edge_map.post.support,
          host::event_count_baseline(size, maps.counts, BaselineThreshold::Otsu).mask,
          host::event_count_baseline(size, maps.counts, BaselineThreshold::LogOtsu).mask,
          host::smoothed_abs_baseline(size, maps.maps, params.sigma, BaselineThreshold::Otsu).mask,
          host::smoothed_abs_baseline(size, maps.maps, params.sigma, BaselineThreshold::LogOtsu).mask};
      const std::filesystem::path stem = o.dump / fmt::format("{}_{}_", level.name, k);
      for (size_t m = 0; m < methods.size(); ++m) {
        methods[m].tally.add(host::score_edges(masks[m], truth, o.tolerance));
        if (!o.dump.empty()) dump_mask(stem.string() + methods[m].file + ".png", masks[m], truth, o.tolerance);
      }
      if (!o.dump.empty()) dump_sample(stem, size, maps, edge_map, frame);
    }
    const double pixel_seconds = double(size.width) * size.height * o.duration;
    const std::string label =
        fmt::format("{} (shot noise {} Hz/px, threshold spread {}, leak {} Hz; {:.1f} events/px/s; GT edges {:.0f}% "
                    "of pixels)",
                    level.name, scene.sensor.shot_noise_rate, scene.sensor.threshold_sigma, scene.sensor.leak_rate,
                    events.size() / pixel_seconds, 100.0 * truth_pixels / (double(o.samples) * size.width * size.height));
    for (const Method& m : methods)
      fmt::print("| {} | {} | {:.3f} | {:.3f} | {:.3f} |\n", label, m.name, m.tally.precision(), m.tally.recall(),
                 m.tally.f1());
  }
}

}  // namespace

void register_bench_edge_quality(CLI::App& bench) {
  auto o = std::make_shared<EdgeQualityOptions>();
  auto* command = bench.add_subcommand(
      "edge-quality", "Edge-map precision/recall/F1 against simulator ground truth at three noise levels");
  command->footer(
      "Noise levels: clean (no noise, no threshold spread); moderate (1 Hz shot noise per pixel, spread 0.03,\n"
      "leak 0.1 Hz); noisy (5 Hz, spread 0.05, leak 0.1 Hz). Ground truth: depth discontinuities and strong\n"
      "log-intensity gradients of the ground-truth frame at the middle of the windows (host/edges/edge_quality.hpp).\n"
      "Baselines (host/edges/edge_baselines.hpp): event count and G_sigma * sum |E_t|, each by Otsu on its non-zero\n"
      "values and on their logarithms. Every method sees the same windows and the same tolerance.");
  command->add_option("--scene", o->scene, "Scene file")->required()->check(CLI::ExistingFile);
  command->add_option("--duration", o->duration, "Seconds simulated per noise level")->capture_default_str();
  command->add_option("--window-length", o->window_length, "Seconds per event map")->capture_default_str();
  command->add_option("--samples", o->samples, "Evaluation times per noise level")->capture_default_str()->check(CLI::Range(1, 1000));
  command->add_option("--tolerance", o->tolerance, "Pixel tolerance of a match")->capture_default_str();
  command->add_option("--seed", o->seed, "Override the scene's seed (per-pixel thresholds, noise)");
  command->add_option("--stress", o->stress_rate,
                      "Add a fourth level with this shot-noise rate, Hz per pixel (spread 0.05, leak 0.1 Hz)");
  command->add_option("--dump", o->dump,
                      "Folder for pictures of each sample: LEVEL_K_METHOD.png (green: predicted near GT, red: "
                      "predicted far from GT, grey: GT missed, dark green: GT found), LEVEL_K_events/raw/frame.png");
  add_edge_map_options(*command, o->edge);
  add_device_options(*command, o->device, ProfileFlag::None);
  command->callback([o] { run_edge_quality(*o); });
}

}  // namespace e2egs::tools
