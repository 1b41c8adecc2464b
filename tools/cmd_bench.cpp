// e2egs bench: throughput of the engine's kernels on a device, as medians over repeated runs.

#include "engine/primitives/radix_sort.hpp"
#include "engine/primitives/reduce.hpp"
#include "engine/primitives/scan.hpp"
#include "host/gpu/event_maps.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <memory>
#include <random>

namespace e2egs::tools {
namespace {

struct BenchOptions {
  std::vector<uint32_t> sizes;
  int repeats = 7;
  uint32_t width = 640, height = 480;
  uint32_t windows = 1;
  DeviceOptions device;
};

void print_header(const engine::Context& context, int repeats) {
  fmt::print("device: {} ({}), medians of {} runs after a warm-up\n", context.info().name,
             context.info().type_name(), repeats);
  fmt::print("| {:<28} | {:>10} | {:>12} | {:>12} | {:>16} |\n", "kernel", "elements", "GPU ms", "wall ms",
             "M elements/s (GPU)");
  fmt::print("|{:-<30}|{:->12}|{:->14}|{:->14}|{:->20}|\n", "", "", "", "", "");
}

void print_row(const std::string& name, uint64_t n, const Timing& t) {
  fmt::print("| {:<28} | {:>10} | {:>12.3f} | {:>12.3f} | {:>18.1f} |\n", name, n, t.gpu_ms, t.wall_ms,
             t.gpu_ms > 0 ? static_cast<double>(n) / t.gpu_ms * 1e-3 : 0.0);
}

std::vector<uint32_t> random_words(size_t n, uint32_t seed, uint32_t mask = 0xFFFFFFFFu) {
  std::mt19937 rng(seed);
  std::vector<uint32_t> v(n);
  for (auto& x : v) x = rng() & mask;
  return v;
}

void bench_primitives(const BenchOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const engine::Scan scan(cache);
  const engine::RadixSort sort(cache);
  const engine::Reduce reduce(cache);
  print_header(context, o.repeats);
  for (uint32_t n : o.sizes) {
    const auto data = random_words(n, 1);
    engine::Buffer input = engine::device_buffer<uint32_t>(context, n, "bench input");
    engine::Buffer output = engine::device_buffer<uint32_t>(context, n, "bench output");
    engine::Buffer values = engine::device_buffer<uint32_t>(context, n, "bench values");
    engine::Buffer result = engine::device_buffer<uint32_t>(context, 1, "bench result");
    engine::upload(context, input, data);

    engine::Scan::Scratch scan_scratch(context, n);
    print_row("scan (exclusive, uint32)", n, time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                scan.record(b, input, output, n, scan_scratch);
              }));

    engine::Reduce::Scratch reduce_scratch(context);
    print_row("reduce sum (float)", n, time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                reduce.record(b, engine::ReduceOp::SumFloat, input, n, result, reduce_scratch);
              }));
    print_row("reduce max (uint)", n, time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                reduce.record(b, engine::ReduceOp::MaxUint, input, n, result, reduce_scratch);
              }));

    engine::RadixSort::Scratch sort_scratch(context, n);
    for (uint32_t bits : {32u, 16u}) {
      print_row(fmt::format("radix sort {}-bit key+value", bits), n,
                time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                  // Re-copy the unsorted keys each run, so every run sorts the same input.
                  b.copy(input, output);
                  b.barrier();
                  sort.record(b, output, values, n, bits, sort_scratch);
                }));
      // Up to the limit record() sorts in one workgroup; the tiled dispatches beside it.
      if (n <= sort.small_sort_limit() && n > 1)
        print_row(fmt::format("radix sort {}-bit key+value, tiled", bits), n,
                  time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                    b.copy(input, output);
                    b.barrier();
                    sort.record_tiled(b, output, values, n, bits, sort_scratch);
                  }));
    }
  }
}

void bench_accumulate(const BenchOptions& o) {
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  const host::EventMapAccumulator accumulator(cache);
  print_header(context, o.repeats);
  std::mt19937 rng(7);
  for (uint32_t n : o.sizes) {
    host::EventStream events;
    events.sensor = {o.width, o.height};
    events.reserve(n);
    std::uniform_int_distribution<uint32_t> col(0, o.width - 1), row(0, o.height - 1), pol(0, 1);
    for (uint32_t i = 0; i < n; ++i)
      events.push_back(i * 1e-6, static_cast<uint16_t>(col(rng)), static_cast<uint16_t>(row(rng)),
                       pol(rng) ? int8_t{1} : int8_t{-1});
    host::DeviceEvents device_events(context, events);
    std::vector<host::IndexWindow> windows(o.windows);
    for (uint32_t w = 0; w < o.windows; ++w)
      windows[w] = {static_cast<uint32_t>(uint64_t{n} * w / o.windows),
                    static_cast<uint32_t>(uint64_t{n} * (w + 1) / o.windows)};
    host::EventMapBuffers buffers(context, events.sensor, o.windows);
    print_row(fmt::format("accumulate {}x{} {} window(s)", o.width, o.height, o.windows), n,
              time_batches(context, o.repeats, [&](engine::CommandBatch& b) {
                accumulator.record(b, device_events, windows, {0.2f, 0.2f}, buffers);
              }));
  }
}

}  // namespace

void register_bench(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Measure kernel throughput (medians over repeated runs)");
  bench->require_subcommand(1);

  auto primitives = std::make_shared<BenchOptions>();
  primitives->sizes = {1u << 20, 1u << 24};
  auto* p = bench->add_subcommand("primitives", "Scan, radix sort and reductions of uint32/float");
  p->add_option("--sizes", primitives->sizes, "Element counts")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::Range(1u, 100'000'000u));
  p->add_option("--repeats", primitives->repeats, "Timed runs per row")->capture_default_str()->check(CLI::Range(1, 1000));
  add_device_options(*p, primitives->device, ProfileFlag::Always);
  p->callback([primitives] { bench_primitives(*primitives); });

  auto accumulate = std::make_shared<BenchOptions>();
  accumulate->sizes = {1000000u, 10000000u};
  auto* a = bench->add_subcommand("accumulate", "Event-map accumulation of uniformly random events");
  a->add_option("--events", accumulate->sizes, "Event counts")->capture_default_str()->delimiter(',');
  a->add_option("--repeats", accumulate->repeats, "Timed runs per row")->capture_default_str()->check(CLI::Range(1, 1000));
  a->add_option("--width", accumulate->width, "Sensor width")->capture_default_str()->check(CLI::Range(1, 65535));
  a->add_option("--height", accumulate->height, "Sensor height")->capture_default_str()->check(CLI::Range(1, 32767));
  a->add_option("--windows", accumulate->windows, "Windows the events are split into, batched in one submit")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  add_device_options(*a, accumulate->device, ProfileFlag::Always);
  a->callback([accumulate] { bench_accumulate(*accumulate); });

  register_bench_readers(*bench);
  register_bench_simulate(*bench);
  register_bench_edge_quality(*bench);
  register_bench_edges(*bench);
  register_bench_optim(*bench);
  register_bench_loss(*bench);
  register_bench_splat(*bench);
}

}  // namespace e2egs::tools
