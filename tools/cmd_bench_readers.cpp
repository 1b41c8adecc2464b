// e2egs bench readers: how fast each event format reads, as medians over repeated reads of the
// same synthetic events (written once per format into a temporary folder, read from page cache).

#include "host/events/dataset.hpp"
#include "host/events/replica_npy.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "tools/bench_timing.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <random>

namespace e2egs::tools {
namespace {

struct ReaderBenchOptions {
  uint32_t events = 2'000'000;
  int repeats = 5;
};

// A temporary folder, removed with its contents at scope end.
struct ScratchFolder {
  std::filesystem::path path = std::filesystem::temp_directory_path() / fmt::format("e2egs-bench-readers-{}", ::getpid());
  ScratchFolder() { std::filesystem::create_directories(path); }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

// Events at whole microseconds (every format then holds them exactly), about 1 M events/s.
host::EventStream synthetic_events(uint32_t n) {
  std::mt19937 rng(17);
  host::EventStream s;
  s.sensor = {640, 480};
  s.reserve(n);
  int64_t us = 0;
  for (uint32_t i = 0; i < n; ++i) {
    us += rng() % 3;
    s.push_back(static_cast<double>(us) / 1e6, static_cast<uint16_t>(rng() % 640), static_cast<uint16_t>(rng() % 480),
                rng() % 2 ? int8_t{1} : int8_t{-1});
  }
  return s;
}

void write_ecd(const std::filesystem::path& file, const host::EventStream& s) {
  fmt::memory_buffer text;
  for (size_t i = 0; i < s.size(); ++i)
    fmt::format_to(std::back_inserter(text), "{:.6f} {} {} {}\n", s.t[i], s.x[i], s.y[i], s.p[i] > 0 ? 1 : 0);
  host::write_atomically(file, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw host::InputError(fmt::format("{}: cannot write", temporary.string()));
  });
}

struct Row {
  std::string name;
  std::filesystem::path file;
  std::function<host::EventStream()> read;
};

void run_bench_readers(const ReaderBenchOptions& o) {
  const ScratchFolder scratch;
  const host::EventStream events = synthetic_events(o.events);
  const std::filesystem::path dir = scratch.path;
  const host::SensorSize sensor = events.sensor;
  write_ecd(dir / "events.txt", events);
  host::write_tumvie_events(dir / "blosc-events.h5", events);
  host::write_tumvie_events(dir / "plain-events.h5", events, {.compress = false});
  host::write_replica_events(dir / "f8.npy", events);
  host::write_replica_events(dir / "f4.npy", events, {.dtype = host::NpyDtype::Float32});
  const double t0 = events.t[events.size() / 2], t1 = events.t[events.size() / 2 + events.size() / 10];

  const std::vector<Row> rows = {
      {"ECD text", dir / "events.txt", [&] { return host::read_events(dir / "events.txt", host::EventFormat::Ecd, sensor); }},
      {"TUM-VIE h5, Blosc", dir / "blosc-events.h5", [&] { return host::read_tumvie_events(dir / "blosc-events.h5", sensor); }},
      {"TUM-VIE h5, uncompressed", dir / "plain-events.h5",
       [&] { return host::read_tumvie_events(dir / "plain-events.h5", sensor); }},
      {"TUM-VIE h5, Blosc, 10% slice", dir / "blosc-events.h5",
       [&] { return host::TumVieEventFile(dir / "blosc-events.h5", sensor).read_slice(t0, t1); }},
      {"Replica npy float64", dir / "f8.npy", [&] { return host::read_replica_events(dir / "f8.npy", {.sensor = sensor}); }},
      {"Replica npy float32", dir / "f4.npy", [&] { return host::read_replica_events(dir / "f4.npy", {.sensor = sensor}); }},
  };

  fmt::print("{} synthetic events ({}x{}), medians of {} reads after a warm-up, from page cache\n", o.events,
             sensor.width, sensor.height, o.repeats);
  fmt::print("| {:<30} | {:>9} | {:>10} | {:>10} | {:>14} |\n", "format", "file MB", "events", "read ms", "M events/s");
  fmt::print("|{:-<32}|{:->11}|{:->12}|{:->12}|{:->16}|\n", "", "", "", "", "");
  for (const Row& row : rows) {
    std::vector<double> ms;
    size_t count = 0;
    for (int r = -1; r < o.repeats; ++r) {
      const auto start = std::chrono::steady_clock::now();
      count = row.read().size();
      const double elapsed = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      if (r >= 0) ms.push_back(elapsed);
    }
    const double median_ms = median(ms);
    fmt::print("| {:<30} | {:>9.1f} | {:>10} | {:>10.1f} | {:>14.1f} |\n", row.name,
               static_cast<double>(std::filesystem::file_size(row.file)) / 1e6, count, median_ms,
               static_cast<double>(count) / median_ms * 1e-3);
  }
}

}  // namespace

void register_bench_readers(CLI::App& bench) {
  auto options = std::make_shared<ReaderBenchOptions>();
  auto* command = bench.add_subcommand("readers", "Event file reading throughput per format (synthetic events)");
  command->add_option("--events", options->events, "Events written and read per format")
      ->capture_default_str()
      ->check(CLI::Range(1u, 400'000'000u));
  command->add_option("--repeats", options->repeats, "Timed reads per format")->capture_default_str()->check(CLI::Range(1, 1000));
  command->callback([options] { run_bench_readers(*options); });
}

}  // namespace e2egs::tools
