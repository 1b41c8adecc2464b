// e2egs accumulate: one event map over a time window, written as an image.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/events/dataset.hpp"
#include "host/gpu/event_maps.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "tools/commands.hpp"
#include "tools/event_input.hpp"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>

namespace e2egs::tools {
namespace {

struct AccumulateOptions {
  EventWindowOptions window;
  std::filesystem::path out;
  float contrast = 0.2f;
  DeviceOptions device;
};

void run_accumulate(const AccumulateOptions& o) {
  using host::InputError;
  host::check_writable(o.out);
  if (!std::unique_ptr<OIIO::ImageOutput>(OIIO::ImageOutput::create(o.out.string())))
    throw InputError(fmt::format("{}: no image format for extension '{}' (use .png or .exr)", o.out.string(),
                                 o.out.extension().string()));

  const auto start = std::chrono::steady_clock::now();
  const EventInput input = read_event_window(o.window);
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const host::EventStream& events = input.events;
  const std::optional<host::SensorSize> sensor = input.sensor;
  const std::filesystem::path& file = input.file;
  const host::EventFormat format = input.format;
  const size_t first = 0, last = events.size();
  fmt::print("read {} events of [{}, {}) s from {} ({}) in {:.3f} s\n", events.size(), o.window.t0, o.window.t1,
             file.string(), host::event_format_name(format), read_s);

  engine::Context context({.device = o.device.device, .validation = o.device.validation});
  engine::PipelineCache cache(context);
  engine::Profiler profiler;
  host::DeviceEvents device_events(context, events);
  const host::IndexWindow window{static_cast<uint32_t>(first), static_cast<uint32_t>(last)};
  const host::EventMaps maps = host::accumulate_event_maps(context, cache, device_events, {&window, 1},
                                                           {o.contrast, o.contrast}, o.device.profile ? &profiler : nullptr);
  host::write_signed_map(o.out, sensor->width, sensor->height, maps.maps);
  fmt::print("wrote {} ({}x{}, {} events in [{}, {}) s, contrast {}) on {}\n", o.out.string(), sensor->width,
             sensor->height, last - first, o.window.t0, o.window.t1, o.contrast, context.info().name);
  if (o.device.profile) fmt::print("{}", profiler.report());
}

}  // namespace

void register_accumulate(CLI::App& app) {
  auto options = std::make_shared<AccumulateOptions>();
  auto* command = app.add_subcommand(
      "accumulate",
      "Accumulate the events of [t0, t1) into an event map E = C * sum(polarity) per pixel.\n"
      "PNG output: diverging colour map (red positive, blue negative) normalised to the 99th\n"
      "percentile of |E|. EXR output: the raw float values of E, one channel.");
  // --events was this command's only name before the others took --data; both work.
  add_event_window_options(*command, options->window, "--data,--events");
  command->add_option("--out", options->out, "Output image: .png or .exr")->required();
  command->add_option("--contrast", options->contrast, "Contrast threshold C")
      ->capture_default_str()
      ->check(positive_number());
  add_device_options(*command, options->device);
  command->callback([options] { run_accumulate(*options); });
}

}  // namespace e2egs::tools
