// e2egs bench edges: GPU edge-map time (host/gpu/edge_maps.hpp) on synthetic event maps of a
// moving straight edge over sparse noise, as medians over repeated runs.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/edge_maps.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>

namespace e2egs::tools {

void register_bench_edges(CLI::App& bench);

namespace {

struct BenchEdgesOptions {
  uint32_t width = 346, height = 260;
  uint32_t windows = 4;
  uint32_t patch = 16;
  int repeats = 7;
  DeviceOptions device;
};

// T maps of an edge at 30 degrees sweeping 3 px per window, plus 2% noise events.
std::vector<float> synthetic_maps(uint32_t w, uint32_t h, uint32_t windows) {
  std::mt19937_64 rng(7);
  std::bernoulli_distribution noise(0.02), positive(0.5);
  const double nx = std::cos(0.5), ny = std::sin(0.5), c0 = 0.3 * std::min(w, h);
  std::vector<float> maps(size_t{windows} * w * h, 0.0f);
  for (uint32_t t = 0; t < windows; ++t)
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        float& e = maps[(size_t{t} * h + y) * w + x];
        const double o = nx * x + ny * y;
        if (o >= c0 + 3.0 * t && o < c0 + 3.0 * (t + 1)) e += 0.6f;
        if (noise(rng)) e += positive(rng) ? 0.2f : -0.2f;
      }
  return maps;
}

void bench_edges(const BenchEdgesOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  host::EdgeMapParams params;
  params.windows = o.windows;
  params.patch_size = o.patch;
  host::EdgeMapBuffers buffers(context, {o.width, o.height}, params);
  const std::vector<float> maps = synthetic_maps(o.width, o.height, o.windows);
  engine::Buffer input = engine::device_buffer<float>(context, maps.size(), "bench event maps");
  engine::upload(context, input, maps);
  const host::EdgeMapKernels kernels(cache);
  fmt::print("device: {}; {}x{}, T = {}, p = {}, medians of {} runs after a warm-up\n", context.info().name, o.width,
             o.height, o.windows, o.patch, o.repeats);
  const char* passes[] = {"edges/blur", "edges/scores", "edges/raw", "edges/post"};
  std::vector<double> gpu, wall, per_pass[4];
  size_t edge_patches = 0;
  engine::Profiler profiler;
  for (int r = -1; r < o.repeats; ++r) {
    profiler.clear();
    const auto start = std::chrono::steady_clock::now();
    edge_patches = kernels.compute(engine::BufferRange(input), buffers, &profiler).edge_patches;
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (r < 0) continue;
    wall.push_back(ms);
    double total = 0;
    for (int i = 0; i < 4; ++i) {
      per_pass[i].push_back(profiler.total_ms(passes[i]));
      total += per_pass[i].back();
    }
    gpu.push_back(total);
  }
  fmt::print("| {:<14} | {:>10} |\n", "pass", "GPU ms");
  fmt::print("|{:-<16}|{:->12}|\n", "", "");
  for (int i = 0; i < 4; ++i) fmt::print("| {:<14} | {:>10.3f} |\n", passes[i], median(per_pass[i]));
  fmt::print("| {:<14} | {:>10.3f} |\n", "edge map, GPU", median(gpu));
  fmt::print("| {:<14} | {:>10.3f} |\n", "edge map, wall", median(wall));
  fmt::print("{} of {} patches are edge patches; 3 submits per edge map (host thresholds between)\n", edge_patches,
             buffers.patch_count());
}

}  // namespace

void register_bench_edges(CLI::App& bench) {
  auto o = std::make_shared<BenchEdgesOptions>();
  auto* command = bench.add_subcommand("edges", "GPU edge-map time on synthetic event maps");
  command->add_option("--width", o->width, "Image width")->capture_default_str()->check(CLI::Range(16u, 8192u));
  command->add_option("--height", o->height, "Image height")->capture_default_str()->check(CLI::Range(16u, 8192u));
  command->add_option("--windows", o->windows, "T, event maps per edge map")->capture_default_str()->check(CLI::Range(2u, 64u));
  command->add_option("--patch", o->patch, "Patch size p")->capture_default_str()->check(CLI::Range(1u, 256u));
  command->add_option("--repeats", o->repeats, "Timed runs")->capture_default_str()->check(CLI::Range(1, 100));
  add_device_options(*command, o->device, ProfileFlag::Always);
  command->callback([o] { bench_edges(*o); });
}

}  // namespace e2egs::tools
