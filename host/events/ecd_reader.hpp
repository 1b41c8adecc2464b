#pragma once
// Event Camera Dataset (ECD) text events: one event per line, "t x y p" with t in seconds and p
// in {0, 1} (also accepted: -1/+1). Blank lines and lines starting with '#' are skipped.

#include "host/events/event_stream.hpp"

#include <filesystem>
#include <optional>

namespace e2egs::host {

// With `sensor` known, coordinates outside it are rejected; without it, the stream's sensor is
// left 0x0 for the caller to fill. Throws InputError naming the file and line.
EventStream read_ecd_events(const std::filesystem::path& events_txt, std::optional<SensorSize> sensor = {});

// Sensor size of an ECD folder, from the first frame listed in images.txt (ECD frames are taken
// by the event sensor itself). Empty when the folder has no frames.
std::optional<SensorSize> ecd_sensor_size(const std::filesystem::path& folder);

}  // namespace e2egs::host
