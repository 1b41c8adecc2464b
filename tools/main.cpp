// e2egs: pose-free 3D reconstruction from an event camera (Event-to-Edge Gaussian Splatting).

#include "tools/commands.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>

#ifndef E2EGS_VERSION
#define E2EGS_VERSION "unknown"
#endif

namespace e2egs::tools {

void add_device_options(CLI::App& command, DeviceOptions& options) {
  command.add_option("--device", options.device,
                     "Vulkan device: index or name substring (see 'e2egs devices'); default: the best one");
  command.add_flag("--validation", options.validation, "Run under the Vulkan validation layer");
  command.add_flag("--profile", options.profile, "Print GPU time per pass");
}

CLI::Validator unsigned_64bit() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end)
          return fmt::format("'{}' is not a whole number from 0 to {}", text, UINT64_MAX);
        return {};
      },
      "UINT64");
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end || !std::isfinite(value) || !(value > 0.0))
          return fmt::format("'{}' is not a positive number", text);
        return {};
      },
      "POSITIVE");
}

}  // namespace e2egs::tools

int main(int argc, char** argv) {
  CLI::App app{"e2egs: pose-free 3D reconstruction from an event camera alone\n"
               "(Event-to-Edge Gaussian Splatting on Vulkan compute)",
               "e2egs"};
  app.set_version_flag("--version", std::string("e2egs ") + E2EGS_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);
  // One line, like every other error (CLI11's default adds a second, "Run with --help ...").
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return fmt::format("e2egs: error: {} (see --help)\n", e.what());
  });
  e2egs::tools::register_devices(app);
  e2egs::tools::register_accumulate(app);
  e2egs::tools::register_bench(app);
  e2egs::tools::register_simulate(app);
  e2egs::tools::register_edges(app);
  e2egs::tools::register_eval(app);
  e2egs::tools::register_run(app);
  e2egs::tools::register_render(app);
  e2egs::tools::register_depth(app);
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->check_name(argv[1]);
    if (!known) {
      std::fprintf(stderr, "e2egs: unknown command '%s' (see 'e2egs --help')\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "e2egs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
