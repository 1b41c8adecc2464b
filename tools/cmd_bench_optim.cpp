// e2egs bench optim: the Gaussian optimiser's kernels (host/gpu/gaussian_optimizer.hpp,
// gaussian_densifier.hpp) on random scenes, as medians over repeated runs.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/gaussian_densifier.hpp"
#include "host/gpu/gaussian_optimizer.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

namespace e2egs::tools {

void register_bench_optim(CLI::App& bench);

namespace {

struct BenchOptimOptions {
  std::vector<uint32_t> sizes{20000u, 100000u};
  int repeats = 10;
  DeviceOptions device;
};

// Scales around the clone/split limit of a unit scene, so that densify sees every decision.
std::vector<shared::GaussianParams> random_scene(uint32_t n, std::mt19937& rng) {
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> log_scale(-6.0f, -1.5f), logit(-6.0f, 4.0f);
  std::vector<shared::GaussianParams> out(n);
  for (auto& g : out)
    g = {normal(rng), normal(rng),     normal(rng), log_scale(rng), log_scale(rng), log_scale(rng),
         normal(rng), normal(rng),     normal(rng), normal(rng),    logit(rng),     normal(rng)};
  return out;
}

void row(const std::string& name, uint32_t n, const Timing& t) {
  fmt::print("| {:<26} | {:>9} | {:>9.3f} | {:>9.3f} | {:>13.1f} |\n", name, n, t.gpu_ms, t.wall_ms,
             t.gpu_ms > 0 ? double(n) / t.gpu_ms * 1e-3 : 0.0);
}

void bench_optim(const BenchOptimOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const host::Adam adam(cache);
  const host::DensityStats stats(cache);
  fmt::print("device: {}; medians of {} runs after a warm-up\n", context.info().name, o.repeats);
  fmt::print("| {:<26} | {:>9} | {:>9} | {:>9} | {:>13} |\n", "kernel", "Gaussians", "GPU ms", "wall ms",
             "M Gaussians/s");
  fmt::print("|{:-<28}|{:->11}|{:->11}|{:->11}|{:->15}|\n", "", "", "", "", "");
  std::mt19937 rng(3);
  for (uint32_t n : o.sizes) {
    const auto scene = random_scene(n, rng);
    host::GaussianModel model(context, 2 * n);
    model.upload(scene);
    std::vector<shared::GaussianParams> gradients(n);
    std::normal_distribution<float> normal;
    for (auto& g : gradients) {
      float f[12];
      for (float& x : f) x = 1e-3f * normal(rng);
      std::memcpy(&g, f, sizeof g);
    }
    model.upload_gradients(gradients);
    uint32_t step = 0;
    row("adam step", n, time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
          adam.record(b, model, host::AdamSettings::for_scene(1.0f), ++step);
        }));

    std::vector<shared::ProjectedGaussian> projected(n, shared::ProjectedGaussian{});
    std::vector<float> mean2d(2 * n);
    for (uint32_t i = 0; i < n; ++i) projected[i].radius = i % 3 ? 1 + i % 40 : 0;
    for (float& g : mean2d) g = 1e-5f * normal(rng);
    engine::Buffer projected_buffer = engine::device_buffer<shared::ProjectedGaussian>(context, n, "bench projected");
    engine::Buffer mean2d_buffer = engine::device_buffer<float>(context, 2 * n, "bench mean2d gradient");
    engine::upload(context, projected_buffer, projected);
    engine::upload(context, mean2d_buffer, mean2d);
    row("density stats (one render)", n, time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
          stats.record(b, model, projected_buffer, mean2d_buffer, host::ScreenGradientScale::ndc(640, 480));
        }));

    // Densify changes the model: each run starts from the same scene and statistics.
    host::Densifier densifier(cache, 2 * n);
    std::vector<shared::GaussianStats> st(n);
    for (uint32_t i = 0; i < n; ++i) st[i] = {2e-4f * float(i % 4), 2, i % 30};
    std::vector<double> gpu, wall;
    host::DensifyResult result;
    engine::Profiler profiler;
    for (int r = -1; r < o.repeats; ++r) {
      model.upload(scene);
      model.upload_stats(st);
      profiler.clear();
      const auto start = std::chrono::steady_clock::now();
      result = densifier.run(model, {}, 1, 1, &profiler);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      if (r < 0) continue;
      wall.push_back(ms);
      double total = 0;
      for (const auto& pass : profiler.passes()) total += pass.total_ms;
      gpu.push_back(total);
    }
    row("densify + prune", n, {median(gpu), median(wall)});
    fmt::print("|   densify: {} cloned, {} split, {} pruned -> {} |\n", result.cloned, result.split, result.pruned,
               result.count);
  }
}

}  // namespace

void register_bench_optim(CLI::App& bench) {
  auto o = std::make_shared<BenchOptimOptions>();
  auto* command = bench.add_subcommand("optim", "Adam step, density statistics and densify on random scenes");
  command->add_option("--sizes", o->sizes, "Gaussian counts")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::Range(1u, 100'000'000u));
  command->add_option("--repeats", o->repeats, "Timed runs")->capture_default_str()->check(CLI::Range(1, 1000));
  add_device_options(*command, o->device, ProfileFlag::Always);
  command->callback([o] { bench_optim(*o); });
}

}  // namespace e2egs::tools
