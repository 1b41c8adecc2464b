#pragma once
// IncEventGS's Replica layout: gray_events_data.npy, an N x 4 float32 or float64 array (C order),
// one event per row. The column order is unconfirmed, so it is a parameter (default x, y, t, p);
// values that contradict it (fractional x, t running backwards, p outside {-1, 0, 1}) are
// reported with the row and the order assumed, which is how a wrong order shows itself.
// Polarity may be -1/+1 (IncEventGS) or 0/1, but not both in one file.

#include "host/events/event_stream.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace e2egs::host {

// Which column of a row holds each field.
struct ReplicaColumns {
  uint8_t x = 0, y = 1, t = 2, p = 3;
  bool operator==(const ReplicaColumns&) const = default;
};
// From a permutation of the letters "xytp" ("txyp": t in column 0, ...); throws InputError.
ReplicaColumns parse_replica_columns(std::string_view order);
std::string to_string(ReplicaColumns columns);  // "xytp"

struct ReplicaReadOptions {
  ReplicaColumns columns;
  double seconds_per_unit = 1.0;  // scale of the t column
  std::optional<SensorSize> sensor;  // known: events outside it are rejected; else the stream is 0x0
  std::optional<TimeWindow> window;  // keep only these events (the whole file is still validated)
};

// Memory-maps the file; throws InputError naming the file and the header field or row.
EventStream read_replica_events(const std::filesystem::path& npy, const ReplicaReadOptions& options = {});

enum class NpyDtype { Float32, Float64 };

struct ReplicaWriteOptions {
  NpyDtype dtype = NpyDtype::Float64;
  ReplicaColumns columns;
  bool zero_one_polarity = false;  // write p as 0/1 instead of -1/+1
};

// Writes an NPY 1.0 file of the layout above, atomically (t in seconds).
void write_replica_events(const std::filesystem::path& npy, const EventStream& events,
                          const ReplicaWriteOptions& options = {});

}  // namespace e2egs::host
