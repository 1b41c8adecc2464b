// e2egs bench loss: GPU time of event synthesis + the E2EGS loss, forward and backward
// (host/gpu/event_loss.hpp), on synthetic renders and event maps, as medians over repeated runs.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/event_loss.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>

namespace e2egs::tools {

void register_bench_loss(CLI::App& bench);

namespace {

struct BenchLossOptions {
  uint32_t width = 346, height = 260;
  int repeats = 10;
  DeviceOptions device;
};

void bench_loss(const BenchLossOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const size_t n = size_t{o.width} * o.height;
  // Renders as the splatting renderer lays them out (intensity, then alpha), E and M.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> render0(2 * n), render1(2 * n), events(n), edges(n);
  for (size_t i = 0; i < n; ++i) {
    render0[i] = u(rng);
    render1[i] = render0[i] * (0.9f + 0.2f * u(rng));
    render0[n + i] = render1[n + i] = 0.5f + 0.5f * u(rng);
    events[i] = 0.2f * std::round(4.0f * u(rng) - 2.0f);
    edges[i] = u(rng) < 0.2f ? u(rng) : 0.0f;
  }
  auto upload = [&](const std::vector<float>& v, const char* name) {
    engine::Buffer b = engine::device_buffer<float>(context, v.size(), name);
    engine::upload(context, b, v);
    return b;
  };
  const engine::Buffer r0 = upload(render0, "bench render 0"), r1 = upload(render1, "bench render 1");
  const engine::Buffer e = upload(events, "bench E"), m = upload(edges, "bench M");
  const engine::Buffer results = engine::device_buffer<shared::LossResult>(context, 1, "bench loss result");
  const engine::Buffer grads = engine::device_buffer<float>(context, 2 * n, "bench loss gradients");
  const VkDeviceSize plane = n * sizeof(float);
  const host::EventLossInputs in{{r0, 0, plane}, {r1, 0, plane}, {r0, plane, plane}, {r1, plane, plane}, e, m};
  const host::EventLossOutputs out{results, {grads, 0, plane}, {grads, plane, plane}};
  host::EventLossSettings settings;
  settings.border = 2;
  settings.alpha_threshold = 0.1f;
  host::EventLoss loss(context, cache, o.width, o.height);

  fmt::print("device: {}; {}x{}, medians of {} runs after a warm-up\n", context.info().name, o.width, o.height,
             o.repeats);
  const char* passes[] = {"loss forward", "loss backward"};
  std::vector<double> gpu, wall, per_pass[2];
  engine::Profiler profiler;
  engine::CommandBatch batch(context, &profiler);
  for (int r = -1; r < o.repeats; ++r) {
    profiler.clear();
    const auto start = std::chrono::steady_clock::now();
    loss.record(batch, in, out, settings, 0, 1.0f);
    batch.submit_and_wait();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (r < 0) continue;
    wall.push_back(ms);
    for (int i = 0; i < 2; ++i) per_pass[i].push_back(profiler.total_ms(passes[i]));
    gpu.push_back(per_pass[0].back() + per_pass[1].back());
  }
  fmt::print("| {:<24} | {:>10} |\n", "pass", "GPU ms");
  fmt::print("|{:-<26}|{:->12}|\n", "", "");
  for (int i = 0; i < 2; ++i) fmt::print("| {:<24} | {:>10.3f} |\n", passes[i], median(per_pass[i]));
  fmt::print("| {:<24} | {:>10.3f} |\n", "forward + backward, GPU", median(gpu));
  fmt::print("| {:<24} | {:>10.3f} |\n", "forward + backward, wall", median(wall));
}

}  // namespace

void register_bench_loss(CLI::App& bench) {
  auto o = std::make_shared<BenchLossOptions>();
  auto* command = bench.add_subcommand("loss", "GPU event synthesis + E2EGS loss, forward and backward");
  command->add_option("--width", o->width, "Image width")->capture_default_str()->check(CLI::Range(1u, 8192u));
  command->add_option("--height", o->height, "Image height")->capture_default_str()->check(CLI::Range(1u, 8192u));
  command->add_option("--repeats", o->repeats, "Timed runs")->capture_default_str()->check(CLI::Range(1, 100));
  add_device_options(*command, o->device, ProfileFlag::Always);
  command->callback([o] { bench_loss(*o); });
}

}  // namespace e2egs::tools
