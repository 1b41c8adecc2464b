#pragma once
// The event data a command's --events/--data, --format, --t0/--t1 and --width/--height name: its
// layout, its file, its sensor size, and the events of that time window. Shared by the commands
// that read a window of events, so that they declare, detect, size and complain alike.

#include "host/events/dataset.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace e2egs::tools {

struct EventWindowOptions {
  std::filesystem::path data;
  std::string format;  // empty: detected from the path
  double t0 = 0, t1 = 0;
  uint32_t width = 0, height = 0;  // 0: from the first frame of an images.txt beside the events
};

// Declares `data_flag` (the event data, required), --format, --t0, --t1 (required), --width and --height.
void add_event_window_options(CLI::App& command, EventWindowOptions& options, const std::string& data_flag = "--data");

struct EventInput {
  host::EventFormat format;
  std::filesystem::path file;
  host::SensorSize sensor;
  host::EventStream events;  // of [t0, t1) only
};

// Throws host::InputError for t1 <= t0, an unknown sensor size or a window without events.
EventInput read_event_window(const EventWindowOptions& options);

// Throws host::InputError, naming --t0 and --t1, unless t1 > t0 (NaN included).
void check_time_window(double t0, double t1);

}  // namespace e2egs::tools
