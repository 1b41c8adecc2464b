#include "host/eval/frame_list.hpp"

#include "host/geometry/numeric_text.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace e2egs::host {

std::vector<ListedFrame> read_frame_list(const std::filesystem::path& list) {
  const MappedFile file(list);
  const std::filesystem::path folder = list.parent_path();
  std::vector<ListedFrame> frames;
  for (const DataLine& line : split_data_lines(file.text())) {
    if (line.fields.size() < 2) throw_at_line(list, line.number, "expected 'timestamp relative/path'");
    const double t = parse_finite(list, line.number, "timestamp", line.fields[0]);
    if (!frames.empty() && !(t > frames.back().t))
      throw_at_line(list, line.number,
                    fmt::format("timestamp {:.9f} is not later than the previous line's {:.9f}", t, frames.back().t));
    // The path runs from the second field to the end of the last one: the fields are views into
    // the mapped text, so inner spaces survive.
    const char* begin = line.fields[1].data();
    const char* end = line.fields.back().data() + line.fields.back().size();
    frames.push_back({t, folder / std::string(begin, end), line.number});
  }
  return frames;
}

void write_frame_list(const std::filesystem::path& list, const std::vector<std::pair<double, std::string>>& frames) {
  write_atomically(list, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "w");
    if (!f) throw_in_file(list, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fprintf(f, "# timestamp filename\n");
    for (const auto& [t, path] : frames) std::fprintf(f, "%.9f %s\n", t, path.c_str());
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) throw_in_file(list, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

std::vector<std::pair<size_t, size_t>> associate_frames(const std::vector<ListedFrame>& frames,
                                                        const std::vector<ListedFrame>& renders, double max_dt) {
  std::vector<double> frame_times, render_times;
  for (const ListedFrame& f : frames) frame_times.push_back(f.t);
  for (const ListedFrame& f : renders) render_times.push_back(f.t);
  return associate(frame_times, render_times, max_dt);
}

std::string where_listed(const std::filesystem::path& list, const ListedFrame& frame) {
  return fmt::format("{}:{} ({})", list.string(), frame.line, frame.path.string());
}

}  // namespace e2egs::host
