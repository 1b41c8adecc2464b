#include "tools/event_input.hpp"

#include "host/events/ecd_reader.hpp"
#include "host/io/input_error.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <optional>

namespace e2egs::tools {

void add_event_window_options(CLI::App& command, EventWindowOptions& o, const std::string& data_flag) {
  command
      .add_option(data_flag, o.data,
                  "Event data: an ECD events.txt or folder, a TUM-VIE *events*.h5 or folder, or a Replica "
                  "gray_events_data.npy or folder")
      ->required()
      ->check(CLI::ExistingPath);
  command.add_option("--format", o.format, "ecd, tum-vie or replica (default: detected from the path)");
  command.add_option("--t0", o.t0, "Window start, seconds (inclusive)")->required();
  command.add_option("--t1", o.t1, "Window end, seconds (exclusive)")->required();
  add_size_options(command, o.width, o.height, "Sensor", "the first frame of an images.txt beside the events");
}

EventInput read_event_window(const EventWindowOptions& o) {
  using host::InputError;
  check_time_window(o.t0, o.t1);
  EventInput in;
  in.format = o.format.empty() ? host::detect_event_format(o.data) : host::parse_event_format(o.format);
  in.file = host::event_file(o.data, in.format);
  std::optional<host::SensorSize> sensor;
  if (o.width > 0) sensor = host::SensorSize{o.width, o.height};
  else sensor = host::ecd_sensor_size(in.file.parent_path().empty() ? "." : in.file.parent_path());
  if (!sensor)
    throw InputError(fmt::format("{}: sensor size unknown: pass --width and --height (no frame listed in an "
                                 "images.txt beside it)",
                                 in.file.string()));
  in.sensor = *sensor;
  // Only the window is read (TUM-VIE files are sliced through /ms_to_idx).
  in.events = host::read_events(o.data, in.format, sensor, host::TimeWindow{o.t0, o.t1});
  if (in.events.empty())
    throw InputError(fmt::format("no events in [{}, {}) s in {}", o.t0, o.t1, in.file.string()));
  return in;
}

void check_time_window(double t0, double t1) {
  if (!(t1 > t0)) throw host::InputError(fmt::format("--t1 ({}) must be greater than --t0 ({})", t1, t0));
}

}  // namespace e2egs::tools
