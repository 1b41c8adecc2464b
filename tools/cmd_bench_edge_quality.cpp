// e2egs bench edge-quality: precision, recall and F1 of the temporal-coherence edge map against
// two baselines, on simulated data with ground truth, at three sensor-noise levels.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/edges/edge_baselines.hpp"
#include "host/edges/edge_map.hpp"
#include "host/edges/edge_quality.hpp"
#include "host/sim/scene.hpp"
#include "host/sim/simulator.hpp"
#include "tools/commands.hpp"
#include "tools/edge_windows.hpp"

#include <fmt/format.h>

#include <memory>

namespace e2egs::tools {
namespace {

struct EdgeQualityOptions {
  std::filesystem::path scene;
  double duration = 0.8;
  uint32_t windows = 4;
  double window_length = 0.01;
  uint32_t samples = 6;
  uint32_t tolerance = 2;
  DeviceOptions device;
};

struct NoiseLevel {
  const char* name;
  std::vector<std::pair<std::string, std::string>> overrides;
};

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

void run_edge_quality(const EdgeQualityOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const std::vector<NoiseLevel> levels = {
      {"clean", {{"sensor.shot_noise_rate", "0"}, {"sensor.threshold_sigma", "0"}, {"sensor.leak_rate", "0"}}},
      {"moderate", {{"sensor.shot_noise_rate", "1"}, {"sensor.threshold_sigma", "0.03"}, {"sensor.leak_rate", "0.1"}}},
      {"noisy", {{"sensor.shot_noise_rate", "5"}, {"sensor.threshold_sigma", "0.05"}, {"sensor.leak_rate", "0.1"}}},
  };
  host::EdgeMapParams params;
  params.windows = o.windows;
  fmt::print("scene {}, {} windows of {} s, {} sample times in [{}, {}] s, tolerance {} px, device {}\n",
             o.scene.string(), o.windows, o.window_length, o.samples, o.windows * o.window_length, o.duration,
             o.tolerance, context.info().name);
  fmt::print("| noise | method | precision | recall | F1 |\n|---|---|---|---|---|\n");
  for (const NoiseLevel& level : levels) {
    auto overrides = level.overrides;
    overrides.emplace_back("duration", fmt::format("{}", o.duration));
    const host::sim::Scene scene = host::sim::load_scene(o.scene, overrides);
    host::sim::Simulator simulator(context, cache, scene);
    const host::EventStream events = simulator.run();
    const host::DeviceEvents device_events(context, events);
    const host::SensorSize size{scene.width, scene.height};
    const host::Contrast contrast{float(scene.sensor.contrast_positive), float(scene.sensor.contrast_negative)};
    Tally ours, counts, smoothed;
    size_t truth_pixels = 0;
    const double span = o.windows * o.window_length;
    for (uint32_t k = 0; k < o.samples; ++k) {
      const double t_end = span + (o.duration - span) * (k + 1) / o.samples;
      const WindowMaps maps = accumulate_windows(context, cache, events, device_events, t_end - span, t_end,
                                                 o.windows, contrast);
      // Ground truth at the middle of the windows' span: the edges swept over it lie around it.
      const host::sim::Frame frame = simulator.render(t_end - span / 2);
      const host::BinaryMask truth = host::ground_truth_edges(size.width, size.height, frame.depth, frame.intensity);
      truth_pixels += truth.count();
      const host::EdgeMapResult edge_map = host::compute_edge_map(size, maps.maps, params);
      ours.add(host::score_edges(edge_map.post.support, truth, o.tolerance));
      counts.add(host::score_edges(host::event_count_baseline(size, maps.counts).mask, truth, o.tolerance));
      smoothed.add(host::score_edges(host::smoothed_abs_baseline(size, maps.maps, params.sigma).mask, truth, o.tolerance));
    }
    for (const auto& [name, t] : {std::pair<const char*, const Tally&>{"temporal coherence (ours)", ours},
                                  {"event count + Otsu", counts},
                                  {"smoothed |E| + Otsu", smoothed}})
      fmt::print("| {} ({} events, GT edges {:.0f}% of pixels) | {} | {:.3f} | {:.3f} | {:.3f} |\n", level.name,
                 events.size(), 100.0 * truth_pixels / (double(o.samples) * size.width * size.height), name,
                 t.precision(), t.recall(), t.f1());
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
      "log-intensity gradients of the ground-truth frame at the middle of the windows (host/edges/edge_quality.hpp).");
  command->add_option("--scene", o->scene, "Scene file")->required()->check(CLI::ExistingFile);
  command->add_option("--duration", o->duration, "Seconds simulated per noise level")->capture_default_str();
  command->add_option("--windows", o->windows, "Event maps per edge map (T)")->capture_default_str()->check(CLI::Range(2, 64));
  command->add_option("--window-length", o->window_length, "Seconds per event map")->capture_default_str();
  command->add_option("--samples", o->samples, "Evaluation times per noise level")->capture_default_str()->check(CLI::Range(1, 1000));
  command->add_option("--tolerance", o->tolerance, "Pixel tolerance of a match")->capture_default_str();
  add_device_options(*command, o->device);
  command->callback([o] { run_edge_quality(*o); });
}

}  // namespace e2egs::tools
