#include "host/events/ecd_reader.hpp"

#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cstring>
#include <cmath>
#include <fstream>

namespace e2egs::host {
namespace {

// Cursor over one line's whitespace-separated fields.
struct Fields {
  const char* cur;
  const char* end;

  bool next(std::string_view& field) {
    while (cur < end && (*cur == ' ' || *cur == '\t' || *cur == '\r')) ++cur;
    if (cur == end) return false;
    const char* start = cur;
    while (cur < end && *cur != ' ' && *cur != '\t' && *cur != '\r') ++cur;
    field = {start, static_cast<size_t>(cur - start)};
    return true;
  }
};

template <typename T>
bool parse_number(std::string_view s, T& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

EventStream read_ecd_events(const std::filesystem::path& events_txt, std::optional<SensorSize> sensor) {
  MappedFile file(events_txt);
  const std::string_view text = file.text();
  EventStream stream;
  if (sensor) stream.sensor = *sensor;
  stream.reserve(text.size() / 24);  // a typical ECD line is ~25 bytes

  size_t line_number = 0;
  double previous_t = -INFINITY;
  const char* cur = text.data();
  const char* const end = text.data() + text.size();
  while (cur < end) {
    const char* line_end = static_cast<const char*>(std::memchr(cur, '\n', static_cast<size_t>(end - cur)));
    if (!line_end) line_end = end;
    ++line_number;
    Fields fields{cur, line_end};
    cur = line_end + 1;

    std::string_view f[5];
    int count = 0;
    while (count < 5 && fields.next(f[count])) ++count;
    if (count == 0 || f[0].front() == '#') continue;
    if (count != 4)
      throw_at_line(events_txt, line_number,
                    fmt::format("expected 4 fields 't x y p', found {}", count == 5 ? "more than 4" : std::to_string(count)));

    double t;
    if (!parse_number(f[0], t) || !std::isfinite(t))
      throw_at_line(events_txt, line_number, fmt::format("timestamp '{}' is not a finite number", f[0]));
    if (t < previous_t)
      throw_at_line(events_txt, line_number,
                    fmt::format("timestamp {} is earlier than the previous event's {}", t, previous_t));
    previous_t = t;

    int64_t x, y;
    if (!parse_number(f[1], x) || x < 0 || x > 65535)
      throw_at_line(events_txt, line_number, fmt::format("x '{}' is not a pixel column", f[1]));
    if (!parse_number(f[2], y) || y < 0 || y > 32767)
      throw_at_line(events_txt, line_number, fmt::format("y '{}' is not a pixel row", f[2]));
    if (sensor && (static_cast<uint32_t>(x) >= sensor->width || static_cast<uint32_t>(y) >= sensor->height))
      throw_at_line(events_txt, line_number,
                    fmt::format("event at ({}, {}) lies outside the {}x{} sensor", x, y, sensor->width, sensor->height));

    int polarity;
    if (!parse_number(f[3], polarity) || (polarity != 0 && polarity != 1 && polarity != -1))
      throw_at_line(events_txt, line_number, fmt::format("polarity '{}' is not 0, 1, -1 or +1", f[3]));
    stream.push_back(t, static_cast<uint16_t>(x), static_cast<uint16_t>(y), polarity == 1 ? int8_t{1} : int8_t{-1});
  }
  return stream;
}

std::optional<SensorSize> ecd_sensor_size(const std::filesystem::path& folder) {
  const std::filesystem::path images_txt = folder / "images.txt";
  std::ifstream in(images_txt);
  if (!in) return std::nullopt;
  std::string line;
  size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.find_first_of(" \t");
    if (space == std::string::npos) throw_at_line(images_txt, line_number, "expected 't path'");
    std::string relative = line.substr(line.find_first_not_of(" \t", space));
    while (!relative.empty() && (relative.back() == '\r' || relative.back() == ' ')) relative.pop_back();
    const ImageSize size = read_image_size(folder / relative);
    return SensorSize{size.width, size.height};
  }
  return std::nullopt;
}

}  // namespace e2egs::host
