#pragma once
// One entry point for event data in any of the supported layouts: detection from a path (a file
// or a dataset folder), a --format flag's names, and reading with an optional time window.

#include "host/events/event_stream.hpp"
#include "host/events/replica_npy.hpp"

#include <filesystem>
#include <optional>
#include <string_view>

namespace e2egs::host {

enum class EventFormat { Ecd, TumVie, ReplicaNpy };

// "ecd", "tum-vie" (also DSEC), "replica"; throws InputError listing the names.
EventFormat parse_event_format(std::string_view name);
std::string_view event_format_name(EventFormat format);

// A folder with events.txt, or a .txt file: Ecd. A .h5/.hdf5 file, or a folder with exactly one
// *events*.h5: TumVie. A .npy file, or a folder with gray_events_data.npy: ReplicaNpy. Otherwise
// InputError saying what was looked for.
EventFormat detect_event_format(const std::filesystem::path& path);

// The event file a path stands for in `format`: the path itself, or the file inside the folder.
std::filesystem::path event_file(const std::filesystem::path& path, EventFormat format);

// Reads with the format's reader. With `sensor` unknown, an ECD folder's is taken from its
// images.txt (when it lists frames); others stay 0x0 for the caller. `window` keeps [t0, t1):
// TUM-VIE reads only that slice of the file; the text and npy readers filter as they go.
EventStream read_events(const std::filesystem::path& path, EventFormat format, std::optional<SensorSize> sensor = {},
                        std::optional<TimeWindow> window = {}, ReplicaColumns replica_columns = {});

}  // namespace e2egs::host
