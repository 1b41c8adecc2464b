#pragma once
// TUM-VIE and DSEC event files (HDF5): /events/x and /events/y (uint16), /events/t (int64 µs),
// /events/p (0/1), /ms_to_idx (uint64: index of the first event at or after each millisecond of
// stored t) and DSEC's optional /t_offset (int64 µs, added to every t). The event datasets are
// usually Blosc-compressed; the Debian plugin folder is searched without any setup.
//
// Files hold hundreds of millions of events, so opening reads only metadata and time slices read
// only their own span (located through /ms_to_idx). Other integer dtypes are accepted and converted
// on read; values that do not fit are reported, not clipped.

#include "host/events/event_stream.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

namespace e2egs::host {

struct H5EventsInfo {
  uint64_t count = 0;                 // events
  int64_t t_offset_us = 0;            // /t_offset, 0 when absent
  double t_first = 0, t_last = 0;     // seconds, t_offset included; 0 for an empty file
  uint64_t ms_entries = 0;            // length of /ms_to_idx, 0 when absent
  std::string x_type, y_type, t_type, p_type;  // stored dtypes, e.g. "uint16", "enum(int8)"
  std::string compression;            // filter pipeline of /events/t, e.g. "blosc" or "none"
};

class TumVieEventFile {
 public:
  // Reads metadata only. With `sensor` known, every read rejects events outside it; without it,
  // streams come back 0x0 for the caller to fill. Throws InputError naming the file and dataset.
  explicit TumVieEventFile(const std::filesystem::path& file, std::optional<SensorSize> sensor = {});
  ~TumVieEventFile();
  TumVieEventFile(TumVieEventFile&&) noexcept;
  TumVieEventFile& operator=(TumVieEventFile&&) noexcept;

  const H5EventsInfo& info() const noexcept;
  const std::filesystem::path& path() const noexcept;

  EventStream read_all() const;
  // Events [first, last) by index, validated (coordinates, polarity, order within the range).
  EventStream read_indices(uint64_t first, uint64_t last) const;
  // Index range of the events with t0 <= t < t1 (seconds, t_offset included): the coarse span from
  // /ms_to_idx (checked against t at its ends), refined on its timestamps. Without /ms_to_idx, a
  // binary search over single timestamps.
  std::pair<uint64_t, uint64_t> index_range(double t0, double t1) const;
  EventStream read_slice(double t0, double t1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

inline EventStream read_tumvie_events(const std::filesystem::path& file, std::optional<SensorSize> sensor = {}) {
  return TumVieEventFile(file, sensor).read_all();
}

struct H5WriteOptions {
  bool compress = true;                  // Blosc (LZ4, byte shuffle); false writes plain chunks
  std::optional<int64_t> t_offset_us;    // written as /t_offset (DSEC) and subtracted from each t
  uint32_t chunk_events = 1u << 16;      // chunk length of every event dataset
};

// Writes the layout above, atomically. t is stored as whole microseconds (rounded). Throws
// InputError for an inconsistent stream or when Blosc is asked for but unavailable.
void write_tumvie_events(const std::filesystem::path& file, const EventStream& events, const H5WriteOptions& options = {});

}  // namespace e2egs::host
