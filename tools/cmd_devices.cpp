// e2egs devices: the Vulkan devices of this machine and what the engine can use on each.

#include "engine/context.hpp"
#include "engine/error.hpp"
#include "engine/pipeline.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

namespace e2egs::tools {
namespace {

// Empty when the device runs the subgroups the kernels assume (the pipeline cache probes them),
// else why not: a device can meet every listed requirement and still fail there.
std::string subgroup_probe_failure(const engine::DeviceInfo& device) {
  try {
    engine::ContextOptions options;
    options.device = std::to_string(device.index);
    engine::Context context(options);
    engine::PipelineCache cache(context);
  } catch (const engine::EngineError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

void register_devices(CLI::App& app) {
  auto* command = app.add_subcommand("devices", "List Vulkan devices with the features the engine uses");
  command->callback([] {
    const auto devices = engine::Context::list_devices();
    if (devices.empty()) {
      fmt::print("no Vulkan devices found (install mesa-vulkan-drivers for lavapipe)\n");
      return;
    }
    const engine::DeviceInfo* chosen = nullptr;
    try {
      chosen = &engine::Context::choose_device(devices, "");
    } catch (const std::exception&) {
    }
    fmt::print("{:<5} {:<40} {:<15} {:<8} {:>8} {:>14} {:>13}  {}\n", "index", "name", "type", "vulkan", "subgroup",
               "size control", "float32 atom", "status");
    for (const engine::DeviceInfo& d : devices) {
      const auto missing = d.missing_requirements();
      std::string status = missing.empty() ? (chosen == &d ? "usable (default)" : "usable") : "unusable: lacks ";
      for (size_t i = 0; i < missing.size(); ++i) status += (i ? ", " : "") + missing[i];
      if (missing.empty())
        if (const std::string failure = subgroup_probe_failure(d); !failure.empty()) status = "unusable: " + failure;
      // The range a pipeline may require; the engine requires `subgroup` where it can.
      const std::string control =
          d.subgroup_size_control ? fmt::format("{}-{}", d.min_subgroup_size, d.max_subgroup_size) : "no";
      fmt::print("{:<5} {:<40} {:<15} {:<8} {:>8} {:>14} {:>13}  {}\n", d.index, d.name, d.type_name(),
                 d.api_version_string(), d.subgroup_size, control, d.float32_atomic_add_buffer ? "yes" : "no", status);
    }
  });
}

}  // namespace e2egs::tools
