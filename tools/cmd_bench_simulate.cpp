// e2egs bench simulate: rendering and event-simulation throughput of the simulator on a scene.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/sim/scene.hpp"
#include "host/sim/simulator.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <chrono>
#include <memory>

namespace e2egs::tools {
namespace {

struct BenchSimulateOptions {
  std::filesystem::path scene;
  double duration = 0.3;
  int repeats = 3;
  DeviceOptions device;
};

void bench_simulate(const BenchSimulateOptions& o) {
  host::sim::Scene scene = host::sim::load_scene(o.scene, {{"duration", fmt::format("{}", o.duration)}});
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  host::sim::Simulator simulator(context, cache, scene);
  fmt::print("device: {}; scene {} ({}x{}, supersample {}), {} s of it, medians of {} runs after a warm-up\n",
             context.info().name, scene.name, scene.width, scene.height, scene.render.supersample, o.duration,
             o.repeats);
  std::vector<double> render_ms, events_per_s, samples_per_s;
  for (int r = -1; r < o.repeats; ++r) {
    const auto a = std::chrono::steady_clock::now();
    const int renders = 10;
    for (int i = 0; i < renders; ++i) simulator.render(o.duration * i / renders);
    const auto b = std::chrono::steady_clock::now();
    host::sim::SimulationStats stats;
    const host::EventStream events = simulator.run(&stats);
    if (r < 0) continue;
    render_ms.push_back(std::chrono::duration<double, std::milli>(b - a).count() / renders);
    events_per_s.push_back(events.size() / stats.wall_seconds);
    samples_per_s.push_back(stats.steps / stats.wall_seconds);
  }
  const Timing render_only = time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
    for (int i = 0; i < 10; ++i) simulator.record_render(b, o.duration * i / 10);
  });
  fmt::print("| render kernel (GPU time) | {:.2f} ms | {:.1f} frames/s |\n", render_only.gpu_ms / 10,
             10000.0 / render_only.gpu_ms);
  fmt::print("| ground-truth render with readback | {:.2f} ms | {:.1f} frames/s |\n", median(render_ms),
             1000.0 / median(render_ms));
  fmt::print("| event simulation | {:.3f} M events/s | {:.0f} samples/s |\n", median(events_per_s) * 1e-6,
             median(samples_per_s));
}

}  // namespace

void register_bench_simulate(CLI::App& bench) {
  auto o = std::make_shared<BenchSimulateOptions>();
  auto* command = bench.add_subcommand("simulate", "Simulator throughput: rendered frames/s and simulated events/s");
  command->add_option("--scene", o->scene, "Scene file")->required()->check(CLI::ExistingFile);
  command->add_option("--duration", o->duration, "Seconds of the scene to simulate per run")->capture_default_str();
  command->add_option("--repeats", o->repeats, "Timed runs")->capture_default_str()->check(CLI::Range(1, 100));
  add_device_options(*command, o->device, ProfileFlag::Always);
  command->callback([o] { bench_simulate(*o); });
}

}  // namespace e2egs::tools
