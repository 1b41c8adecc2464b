// e2egs: pose-free 3D reconstruction from an event camera (Event-to-Edge Gaussian Splatting).

#include "tools/commands.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <new>
#include <optional>
#include <string>
#include <utility>

#ifndef E2EGS_VERSION
#define E2EGS_VERSION "unknown"
#endif

namespace e2egs::tools {

void add_device_options(CLI::App& command, DeviceOptions& options, ProfileFlag profile_flag) {
  command.add_option("--device", options.device,
                     "Vulkan device: index or name substring (see 'e2egs devices'); default: the best one");
  command.add_flag("--validation", options.validation, "Run under the Vulkan validation layer");
  if (profile_flag == ProfileFlag::Optional) command.add_flag("--profile", options.profile, "Print GPU time per pass");
  if (profile_flag == ProfileFlag::Always)
    command.add_flag("--profile", options.profile, "Changes nothing: benchmarks print their GPU times anyway");
}

namespace {

// The whole text read as one T by from_chars (no sign for unsigned T, no hex, no spaces), or nothing.
template <typename T>
std::optional<T> parse_whole(const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (text.empty() || error != std::errc() || stop != end) return std::nullopt;
  return value;
}

CLI::Validator validator(std::function<bool(const std::string&)> accepts, std::string what, std::string name) {
  return CLI::Validator(
      [accepts = std::move(accepts), what = std::move(what)](std::string& text) -> std::string {
        return accepts(text) ? std::string() : fmt::format("'{}' is not {}", text, what);
      },
      std::move(name));
}

// A finite number above 0 (or at or above it with `zero_too`), for the bounds number_in cannot
// state: it has no infinite end.
CLI::Validator finite_from_zero(bool zero_too, std::string what, std::string name) {
  return validator(
      [zero_too](const std::string& text) {
        const std::optional<double> value = parse_whole<double>(text);
        return value && std::isfinite(*value) && (zero_too ? *value >= 0.0 : *value > 0.0);
      },
      std::move(what), std::move(name));
}


}  // namespace

CLI::Validator unsigned_64bit() {
  return validator([](const std::string& text) { return parse_whole<uint64_t>(text).has_value(); },
                   fmt::format("a whole number from 0 to {}", UINT64_MAX), "UINT64");
}

CLI::Validator number_in(double lo, double hi, Ends ends) {
  return validator(
      [=](const std::string& text) {
        const std::optional<double> value = parse_whole<double>(text);
        if (!value) return false;
        const double v = *value;  // every comparison below is false for NaN
        return (ends == Ends::OpenBelow ? v > lo : v >= lo) && (ends == Ends::OpenAbove ? v < hi : v <= hi);
      },
      fmt::format("a number in {}{}, {}{}", ends == Ends::OpenBelow ? "(" : "[", lo, hi,
                  ends == Ends::OpenAbove ? ")" : "]"),
      "NUMBER");
}

CLI::Validator positive_number() { return finite_from_zero(false, "a positive number", "POSITIVE"); }

CLI::Validator non_negative_number() { return finite_from_zero(true, "a number >= 0", "NONNEGATIVE"); }

void add_size_options(CLI::App& command, uint32_t& width, uint32_t& height, const std::string& what,
                      const std::string& fallback) {
  CLI::Option* w = command.add_option("--width", width, fmt::format("{} width (default: {})", what, fallback))
                       ->check(positive_number());
  CLI::Option* h = command.add_option("--height", height, what + " height")->check(positive_number());
  w->needs(h);
  h->needs(w);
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
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "e2egs: error: out of host memory (the data or a setting asks for more than this machine has)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "e2egs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
