#pragma once
// The event data a command's --events/--data, --format, --width/--height name: its layout, its
// file, its sensor size, and the events of one time window. Shared by the commands that read
// events, so that they detect, size and complain alike.

#include "host/events/dataset.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <optional>
#include <string>

namespace e2egs::tools {

struct EventInput {
  host::EventFormat format;
  std::filesystem::path file;
  host::SensorSize sensor;
  host::EventStream events;  // of [t0, t1) only
};

// Sensor size from the flags, else from the first frame of an images.txt beside the events.
inline EventInput read_event_window(const std::filesystem::path& path, const std::string& format_name,
                                    uint32_t width, uint32_t height, double t0, double t1) {
  using host::InputError;
  if (!(t1 > t0)) throw InputError(fmt::format("--t1 ({}) must be greater than --t0 ({})", t1, t0));
  if ((width == 0) != (height == 0)) throw InputError("--width and --height go together");
  EventInput in;
  in.format = format_name.empty() ? host::detect_event_format(path) : host::parse_event_format(format_name);
  in.file = host::event_file(path, in.format);
  std::optional<host::SensorSize> sensor;
  if (width > 0) sensor = host::SensorSize{width, height};
  else sensor = host::ecd_sensor_size(in.file.parent_path().empty() ? "." : in.file.parent_path());
  if (!sensor)
    throw InputError(fmt::format("{}: sensor size unknown: pass --width and --height (no frame listed in an "
                                 "images.txt beside it)",
                                 in.file.string()));
  in.sensor = *sensor;
  // Only the window is read (TUM-VIE files are sliced through /ms_to_idx).
  in.events = host::read_events(path, in.format, sensor, host::TimeWindow{t0, t1});
  if (in.events.empty()) throw InputError(fmt::format("no events in [{}, {}) s in {}", t0, t1, in.file.string()));
  return in;
}

}  // namespace e2egs::tools
