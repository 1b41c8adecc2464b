#include "host/events/dataset.hpp"

#include "host/events/ecd_reader.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <vector>

namespace e2egs::host {
namespace {

bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

std::string lower_extension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// The folder's *events*.h5 / *events*.hdf5 files, sorted (TUM-VIE: <seq>-events_left.h5 and
// _right.h5 sit side by side, and the user must say which).
std::vector<std::filesystem::path> h5_event_files(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    const auto name = entry.path().filename().string();
    const auto ext = lower_extension(entry.path());
    if ((ext == ".h5" || ext == ".hdf5") && name.find("events") != std::string::npos && is_file(entry.path()))
      found.push_back(entry.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::filesystem::path unique_h5(const std::filesystem::path& folder) {
  const auto found = h5_event_files(folder);
  if (found.size() == 1) return found.front();
  if (found.empty()) throw_in_file(folder, "holds no *events*.h5 file");
  std::string names;
  for (const auto& f : found) names += (names.empty() ? "" : ", ") + f.filename().string();
  throw_in_file(folder, fmt::format("holds several event files ({}); name one", names));
}

void keep_window(EventStream& s, TimeWindow w) {
  const auto [first, last] = s.index_range(w.t0, w.t1);
  auto cut = [&](auto& v) {
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(last), v.end());
    v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(first));
  };
  cut(s.t);
  cut(s.x);
  cut(s.y);
  cut(s.p);
}

}  // namespace

EventFormat parse_event_format(std::string_view name) {
  if (name == "ecd") return EventFormat::Ecd;
  if (name == "tum-vie" || name == "dsec") return EventFormat::TumVie;
  if (name == "replica") return EventFormat::ReplicaNpy;
  throw InputError(fmt::format("unknown event format '{}': expected ecd, tum-vie or replica", name));
}

std::string_view event_format_name(EventFormat format) {
  switch (format) {
    case EventFormat::Ecd: return "ecd";
    case EventFormat::TumVie: return "tum-vie";
    case EventFormat::ReplicaNpy: return "replica";
  }
  return "?";
}

EventFormat detect_event_format(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    if (is_file(path / "events.txt")) return EventFormat::Ecd;
    if (is_file(path / "gray_events_data.npy")) return EventFormat::ReplicaNpy;
    const auto h5 = h5_event_files(path);
    if (h5.size() == 1) return EventFormat::TumVie;
    if (h5.size() > 1) unique_h5(path);  // throws, naming them
    throw_in_file(path, "no event data found: looked for events.txt (ECD), one *events*.h5 (TUM-VIE/DSEC) and "
                        "gray_events_data.npy (Replica) in this folder");
  }
  if (!std::filesystem::exists(path, ec)) throw_in_file(path, "no such file or folder");
  const std::string ext = lower_extension(path);
  if (ext == ".txt") return EventFormat::Ecd;
  if (ext == ".h5" || ext == ".hdf5") return EventFormat::TumVie;
  if (ext == ".npy") return EventFormat::ReplicaNpy;
  throw_in_file(path, fmt::format("unknown event file type '{}': expected .txt (ECD), .h5/.hdf5 (TUM-VIE/DSEC), .npy "
                                  "(Replica) or a dataset folder",
                                  ext));
}

std::filesystem::path event_file(const std::filesystem::path& path, EventFormat format) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) return path;
  switch (format) {
    case EventFormat::Ecd: return path / "events.txt";
    case EventFormat::TumVie: return unique_h5(path);
    case EventFormat::ReplicaNpy: return path / "gray_events_data.npy";
  }
  return path;
}

EventStream read_events(const std::filesystem::path& path, EventFormat format, std::optional<SensorSize> sensor,
                        std::optional<TimeWindow> window, ReplicaColumns replica_columns) {
  const std::filesystem::path file = event_file(path, format);
  switch (format) {
    case EventFormat::Ecd: {
      if (!sensor) sensor = ecd_sensor_size(file.parent_path().empty() ? "." : file.parent_path());
      EventStream s = read_ecd_events(file, sensor);
      if (window) keep_window(s, *window);
      return s;
    }
    case EventFormat::TumVie: {
      const TumVieEventFile h5(file, sensor);
      return window ? h5.read_slice(window->t0, window->t1) : h5.read_all();
    }
    case EventFormat::ReplicaNpy:
      return read_replica_events(file, {.columns = replica_columns, .sensor = sensor, .window = window});
  }
  throw_in_file(path, "unknown event format");
}

}  // namespace e2egs::host
