#pragma once
// Each subcommand of the e2egs program registers itself on the top-level CLI11 app.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace e2egs::tools {

// Options every GPU subcommand takes.
struct DeviceOptions {
  std::string device;
  bool validation = false;
  bool profile = false;
};

// What --profile means for a command: it prints the GPU time per pass (Optional), the command
// prints them anyway (Always: benchmarks; the flag is accepted and changes nothing), or the
// command has no passes to time (None: no flag).
enum class ProfileFlag { Optional, Always, None };
void add_device_options(CLI::App& command, DeviceOptions& options, ProfileFlag profile_flag = ProfileFlag::Optional);

// CLI11 2.1 reads a 64-bit unsigned option with strtoull, which wraps "-1" to 2^64 - 1 and
// saturates past the top; this check takes only decimal digits whose value fits in 64 bits.
CLI::Validator unsigned_64bit();
// A finite number above 0, said in one short line (CLI::PositiveNumber prints DBL_MAX in full).
CLI::Validator positive_number();
// A finite number at or above 0.
CLI::Validator non_negative_number();
// A finite number in [lo, hi], or with one end open; NaN and infinities are refused.
enum class Ends { Closed, OpenAbove, OpenBelow };  // [lo, hi], [lo, hi), (lo, hi]
CLI::Validator number_in(double lo, double hi, Ends ends = Ends::Closed);

// --width and --height of `what` ("Sensor", "Image"): positive, and neither without the other;
// `fallback` says where the size comes from when both are left out.
void add_size_options(CLI::App& command, uint32_t& width, uint32_t& height, const std::string& what,
                      const std::string& fallback);

void register_devices(CLI::App& app);
void register_accumulate(CLI::App& app);
void register_bench(CLI::App& app);
void register_bench_readers(CLI::App& bench);
void register_bench_simulate(CLI::App& bench);
void register_bench_edge_quality(CLI::App& bench);
void register_bench_edges(CLI::App& bench);
void register_bench_optim(CLI::App& bench);
void register_bench_loss(CLI::App& bench);
void register_bench_splat(CLI::App& bench);
void register_simulate(CLI::App& app);
void register_edges(CLI::App& app);
void register_eval(CLI::App& app);
void register_run(CLI::App& app);
void register_render(CLI::App& app);
void register_depth(CLI::App& app);

}  // namespace e2egs::tools
