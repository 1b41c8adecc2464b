// e2egs bench splat: median forward-render time and median training-iteration time (two renders,
// event loss, two backward passes, Adam) on the synthetic workload of bench_splat_scene.hpp, with
// the per-pass GPU breakdown from timestamp queries.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/train/splat_trainer.hpp"
#include "tools/bench_splat_scene.hpp"
#include "tools/bench_timing.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <charconv>
#include <chrono>
#include <map>
#include <memory>
#include <string>

namespace e2egs::tools {

void register_bench_splat(CLI::App& bench);

namespace {

struct Workload {
  uint32_t width, height, gaussians;
};

struct BenchSplatOptions {
  std::vector<std::string> workloads{"346x260x20000", "768x480x100000"};
  int repeats = 7;
  std::string accumulation = "entry-slots";
  std::string subgroup_sums = "butterfly";
  uint32_t pixels_per_invocation = 0;
  uint32_t tile_size = 0;
  DeviceOptions device;
};

Workload parse_workload(const std::string& text) {
  Workload w{};
  char x1 = 0, x2 = 0;
  std::istringstream in(text);
  if (!(in >> w.width >> x1 >> w.height >> x2 >> w.gaussians) || x1 != 'x' || x2 != 'x' || !in.eof() ||
      w.width == 0 || w.height == 0 || w.gaussians == 0)
    throw CLI::ValidationError("--workload", "expected WIDTHxHEIGHTxGAUSSIANS, e.g. 346x260x20000, got '" + text + "'");
  return w;
}

host::GradientAccumulation parse_accumulation(const engine::Context& context, const std::string& name) {
  if (name == "entry-slots") return host::GradientAccumulation::EntrySlots;
  if (name == "atomic") return host::atomic_accumulation(context);
  throw CLI::ValidationError("--accumulation", "expected entry-slots or atomic, got '" + name + "'");
}

host::SubgroupSums parse_subgroup_sums(const std::string& name) {
  if (name == "butterfly") return host::SubgroupSums::Butterfly;
  if (name == "per-component") return host::SubgroupSums::PerComponent;
  throw CLI::ValidationError("--subgroup-sums", "expected butterfly or per-component, got '" + name + "'");
}

struct PassTimes {
  std::map<std::string, std::vector<double>> samples;
  std::vector<std::string> order;
  void add(const engine::Profiler& profiler) {
    for (const auto& pass : profiler.passes()) {
      if (!samples.count(pass.name)) order.push_back(pass.name);
      samples[pass.name].push_back(pass.total_ms);
    }
  }
};

void print_passes(const PassTimes& times) {
  for (const std::string& name : times.order)
    fmt::print("|   {:<32} | {:>10.3f} |\n", name, median(times.samples.at(name)));
}

void bench_workload(engine::Context& context, engine::PipelineCache& cache, const Workload& w,
                    const BenchSplatOptions& o) {
  const BenchCamera bc = bench_camera(w.width, w.height);
  const host::PinholeCamera camera{bc.fx, bc.fy, bc.cx, bc.cy, bc.width, bc.height};
  const auto scene = bench_scene(w.gaussians, bc, 1);

  const host::SplatBackwardKernel kernel{parse_subgroup_sums(o.subgroup_sums), o.pixels_per_invocation};
  host::SplatTrainer trainer(context, cache, camera, w.gaussians, parse_accumulation(context, o.accumulation), 1, kernel,
                             o.tile_size);
  trainer.model().upload(scene);

  // The target event map: this scene seen from the window's end poses, slightly perturbed so that
  // the loss and its gradients are not zero.
  const auto target_scene = bench_scene(w.gaussians, bc, 2);
  host::SplatTrainer target(context, cache, camera, w.gaussians, host::GradientAccumulation::EntrySlots, 1);
  target.model().upload(target_scene);
  const auto i0 = target.render(Eigen::Isometry3d::Identity(), 0.1f).intensity;
  const auto i1 = target.render(bench_pose_end(), 0.1f).intensity;
  std::vector<float> events(camera.pixels()), edges(camera.pixels(), 0.5f);
  auto lin_log = [](float v) {
    const float x = 255.0f * v;
    return x < 20.0f ? x * std::log(20.0f) / 20.0f : std::log(x);
  };
  for (size_t k = 0; k < events.size(); ++k) events[k] = lin_log(i1[k]) - lin_log(i0[k]);
  engine::Buffer events_buffer = engine::device_buffer<float>(context, events.size(), "bench events");
  engine::Buffer edges_buffer = engine::device_buffer<float>(context, edges.size(), "bench edges");
  engine::upload(context, events_buffer, events);
  engine::upload(context, edges_buffer, edges);

  host::KnotTrajectory trajectory;
  trajectory.add_knot(0.0, Eigen::Isometry3d::Identity());
  trajectory.add_knot(1.0, bench_pose_end());
  host::PoseAdam pose_adam;
  host::TrainingStepSettings settings;
  settings.background = 0.1f;
  settings.loss.beta = 1.0f;
  settings.loss.lambda = 0.2f;
  settings.first_knot = 1;
  settings.last_knot = 1;
  settings.pose_learning_rate = 0.0;  // timing only: keep the workload fixed
  const host::TrainingWindow window{engine::BufferRange(events_buffer), engine::BufferRange(edges_buffer), 0.0, 1.0};

  fmt::print("\n{}x{}, {} Gaussians ({} px tiles, {} accumulation, {} subgroup sums, {} pixels per backward "
             "invocation):\n",
             w.width, w.height, w.gaussians, trainer.tile_size(), o.accumulation, o.subgroup_sums,
             host::backward_pixels_per_invocation(context, kernel, trainer.tile_size()));
  fmt::print("| {:<34} | {:>10} |\n", "", "ms");
  fmt::print("|{:-<36}|{:->12}|\n", "", "");

  // Forward: one render, both phases (two submits).
  host::SplatRenderer renderer(context, cache, camera, w.gaussians, o.tile_size);
  PassTimes forward_passes;
  std::vector<double> forward_wall;
  for (int r = -1; r < o.repeats; ++r) {
    engine::Profiler profiler;
    const auto start = std::chrono::steady_clock::now();
    renderer.render(trainer.model().params(), trainer.model().count(), Eigen::Isometry3d::Identity(), 0.1f, &profiler);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (r < 0) continue;
    forward_wall.push_back(ms);
    forward_passes.add(profiler);
  }
  fmt::print("| {:<34} | {:>10.3f} |\n", "forward render, wall", median(forward_wall));
  print_passes(forward_passes);
  fmt::print("| {:<34} | {:>10} |\n", "tile intersections", renderer.intersection_count());

  // Training iteration.
  PassTimes step_passes;
  std::vector<double> step_wall;
  double loss = 0;
  for (int r = -1; r < o.repeats; ++r) {
    engine::Profiler profiler;
    const auto start = std::chrono::steady_clock::now();
    loss = trainer.step({&window, 1}, trajectory, pose_adam, settings, &profiler).loss;
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (r < 0) continue;
    step_wall.push_back(ms);
    step_passes.add(profiler);
  }
  fmt::print("| {:<34} | {:>10.3f} |\n", "training iteration, wall", median(step_wall));
  print_passes(step_passes);
  fmt::print("(loss {:.4g}; GPU pass times are summed over both renders of the iteration)\n", loss);
}

void bench_splat(const BenchSplatOptions& o) {
  std::vector<Workload> workloads;
  for (const std::string& text : o.workloads) workloads.push_back(parse_workload(text));
  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  fmt::print("device: {} ({}), medians of {} runs after a warm-up\n", context.info().name, context.info().type_name(),
             o.repeats);
  for (const Workload& w : workloads) bench_workload(context, cache, w, o);
}

}  // namespace

void register_bench_splat(CLI::App& bench) {
  auto o = std::make_shared<BenchSplatOptions>();
  auto* command = bench.add_subcommand("splat", "Forward render and training-iteration time of the splatting engine");
  command->add_option("--workload", o->workloads, "WIDTHxHEIGHTxGAUSSIANS, repeatable")->capture_default_str();
  command->add_option("--repeats", o->repeats, "Timed runs")->capture_default_str()->check(CLI::Range(1, 100));
  command->add_option("--accumulation", o->accumulation, "Backward accumulation: entry-slots or atomic")
      ->capture_default_str();
  command
      ->add_option("--subgroup-sums", o->subgroup_sums,
                   "How the backward sums gradient components over a subgroup: butterfly or per-component")
      ->capture_default_str();
  command
      ->add_option("--pixels-per-invocation", o->pixels_per_invocation,
                   "Pixels per invocation of the backward rasteriser: 1, 2, 4, 8 or 16 (at most the tile's edge); "
                   "0 = by device")
      ->capture_default_str()
      ->check(CLI::IsMember({0u, 1u, 2u, 4u, 8u, 16u}));
  command
      ->add_option("--tile-size", o->tile_size,
                   "Edge of the rasterisers' screen tiles in pixels: 8 or 16; 0 = by device (8 on CPU devices)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) {
            uint32_t size = 0;
            const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), size);
            const bool read = error == std::errc() && end == text.data() + text.size();
            return read && (size == 0 || shared::splat_tile_size_supported(size)) ? std::string()
                                                                              : "expected 0, 8 or 16, got " + text;
          },
          "0|8|16"));
  add_device_options(*command, o->device, ProfileFlag::Always);
  command->callback([o] { bench_splat(*o); });
}

}  // namespace e2egs::tools
