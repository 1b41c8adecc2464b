#pragma once
// Writes a simulated dataset folder: events (ECD events.txt or TUM-VIE-style HDF5), calib.txt,
// groundtruth.txt (TUM, camera-to-world), images.txt with frames/*.png of ground-truth intensity,
// depth.txt with depth/*.exr, and a copy of the scene file. The folder is assembled beside the
// target and renamed into place when complete, so a failed or interrupted run leaves nothing.

#include "host/events/event_stream.hpp"
#include "host/sim/simulator.hpp"

#include <filesystem>
#include <functional>
#include <string>

namespace e2egs::host::sim {

enum class EventFileFormat { Ecd, H5 };

struct DatasetWriteOptions {
  EventFileFormat format = EventFileFormat::Ecd;
  bool overwrite = false;  // replace an existing folder (else InputError)
  std::filesystem::path scene_file;  // copied as scene.toml
  std::string provenance;            // written to simulate.txt (command line, overrides)
};

// Writes the ECD text form of `events` (t with nanosecond digits, p as 0/1).
void write_ecd_events(const std::filesystem::path& file, const EventStream& events);

void write_dataset(const std::filesystem::path& folder, Simulator& simulator, const EventStream& events,
                   const DatasetWriteOptions& options);

}  // namespace e2egs::host::sim
