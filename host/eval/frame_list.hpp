#pragma once
// Lists of time-stamped images in the ECD images.txt layout: one "timestamp relative/path" a
// line (seconds; the path relative to the list's folder, and may contain spaces), '#' comments
// and blank lines skipped. Ground-truth frames come in this layout, and `e2egs render` / `run`
// are to write their renders with an images.txt of the same layout beside them
// (write_frame_list), which is what `e2egs eval --renders` reads.

#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace e2egs::host {

struct ListedFrame {
  double t = 0.0;
  std::filesystem::path path;  // the list's folder joined with the listed path
  size_t line = 0;             // 1-based, for error messages
};

// Throws InputError naming file:line for a line without a path, a non-finite time, or a time not
// later than the previous line's (association needs sorted times); an unreadable list names the
// file. The images themselves are not opened.
std::vector<ListedFrame> read_frame_list(const std::filesystem::path& list);

// The same layout written atomically, paths as given (callers pass them relative to the list).
void write_frame_list(const std::filesystem::path& list, const std::vector<std::pair<double, std::string>>& frames);

// (index into `frames`, index into `renders`) pairs by nearest timestamp within max_dt, as evo
// associates trajectories (host/geometry/trajectory.hpp), in the frames' time order.
std::vector<std::pair<size_t, size_t>> associate_frames(const std::vector<ListedFrame>& frames,
                                                        const std::vector<ListedFrame>& renders, double max_dt);

// "list:line (path)", how error messages name a listed image.
std::string where_listed(const std::filesystem::path& list, const ListedFrame& frame);

}  // namespace e2egs::host
