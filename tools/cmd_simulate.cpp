// e2egs simulate: a synthetic event dataset with ground truth from a procedural scene.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/io/input_error.hpp"
#include "host/sim/scene.hpp"
#include "host/sim/sim_output.hpp"
#include "host/sim/simulator.hpp"
#include "tools/commands.hpp"
#include "tools/interrupt.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

namespace e2egs::tools {
namespace {

struct SimulateOptions {
  std::filesystem::path scene;
  std::filesystem::path out;
  std::optional<uint32_t> seed;
  std::string format = "ecd";
  std::vector<std::string> sets;
  bool force = false;
  bool quiet = false;
  DeviceOptions device;
};

std::vector<std::pair<std::string, std::string>> parse_overrides(const std::vector<std::string>& sets) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& s : sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw host::InputError(fmt::format("--set '{}': expected key=value, e.g. sensor.shot_noise_rate=5", s));
    out.emplace_back(s.substr(0, eq), s.substr(eq + 1));
  }
  return out;
}

void run_simulate(const SimulateOptions& o) {
  const auto overrides = parse_overrides(o.sets);
  host::sim::Scene scene = host::sim::load_scene(o.scene, overrides);
  if (o.seed) scene.seed = *o.seed;
  std::error_code ec;
  if (std::filesystem::exists(o.out, ec) && !o.force)
    throw host::InputError(fmt::format("{}: exists already (pass --force to replace it)", o.out.string()));

  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  host::sim::Simulator simulator(context, cache, scene);
  install_interrupt_handler();

  const auto start = std::chrono::steady_clock::now();
  host::sim::SimulationStats stats;
  const host::EventStream events = simulator.run(&stats, [&](double t, uint64_t n) {
    if (!o.quiet) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double eta = t > 0 ? wall * (scene.duration - t) / t : 0;
      std::fprintf(stderr, "\rsimulate %s: t %.3f / %.3f s, %llu events, %.2f M events/s, ETA %.0f s   ",
                   scene.name.c_str(), t, scene.duration, static_cast<unsigned long long>(n), n / wall * 1e-6, eta);
    }
    return !interrupted();
  });
  if (!o.quiet) std::fprintf(stderr, "\n");
  if (interrupted()) throw host::InputError("interrupted: nothing written");

  std::string provenance = fmt::format("scene {}\nseed {}\nformat {}\ndevice {}\n", o.scene.string(), scene.seed,
                                       o.format, context.info().name);
  for (const auto& [k, v] : overrides) provenance += fmt::format("set {}={}\n", k, v);
  host::sim::write_dataset(o.out, simulator, events,
                           {o.format != "ecd" ? host::sim::EventFileFormat::H5 : host::sim::EventFileFormat::Ecd,
                            o.force, o.scene, provenance});
  fmt::print("wrote {}: {} events over {} s ({}x{}), {} samples (at most {:.2f} px of image motion apart), "
             "{:.2f} s simulating ({:.2f} M events/s, {:.0f} samples/s) on {}\n",
             o.out.string(), events.size(), scene.duration, scene.width, scene.height, stats.steps,
             stats.max_pixel_motion, stats.wall_seconds, events.size() / stats.wall_seconds * 1e-6,
             stats.steps / stats.wall_seconds, context.info().name);
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* command = app.add_subcommand("simulate", "Simulate an event camera moving through a procedural scene");
  command->footer(
      "Writes DIR/: events.txt (ECD: t x y p) or <name>-events_left.h5 (TUM-VIE layout), calib.txt,\n"
      "groundtruth.txt (TUM, camera-to-world), images.txt + frames/*.png, depth.txt + depth/*.exr,\n"
      "scene.toml and simulate.txt. The same scene, seed and device give the same bytes.");
  command->add_option("--scene", o->scene, "Scene file (assets/scenes/*.toml)")->required()->check(CLI::ExistingFile);
  command->add_option("--out", o->out, "Output folder")->required();
  command->add_option("--seed", o->seed, "Override the scene's seed (thresholds, noise)");
  // tum-vie, the name the reading commands' --format gives this layout, is taken for h5.
  command
      ->add_option("--format", o->format, "Event file format: ecd (events.txt) or h5 (TUM-VIE layout; also tum-vie)")
      ->check(CLI::IsMember({"ecd", "h5", "tum-vie"}))
      ->capture_default_str();
  command->add_option("--set", o->sets, "Override a scene key, e.g. --set sensor.shot_noise_rate=5 (repeatable)");
  command->add_flag("--force", o->force, "Replace an existing output folder");
  command->add_flag("--quiet", o->quiet, "No progress line");
  add_device_options(*command, o->device, ProfileFlag::None);
  command->callback([o] { run_simulate(*o); });
}

}  // namespace e2egs::tools
