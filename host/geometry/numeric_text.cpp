#include "host/geometry/numeric_text.hpp"

#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace e2egs::host {

std::vector<DataLine> split_data_lines(std::string_view text) {
  std::vector<DataLine> lines;
  size_t number = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    ++number;
    const std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;

    DataLine data{number, {}};
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i == line.size()) break;
      const size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      data.fields.push_back(line.substr(start, i - start));
    }
    if (data.fields.empty() || data.fields.front().front() == '#') continue;
    lines.push_back(std::move(data));
  }
  return lines;
}

bool parse_double(std::string_view field, double& out) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), out);
  return ec == std::errc() && ptr == field.data() + field.size();
}

double parse_finite(const std::filesystem::path& file, size_t line, std::string_view name, std::string_view field) {
  double value;
  if (!parse_double(field, value) || !std::isfinite(value))
    throw_at_line(file, line, fmt::format("{} '{}' is not a finite number", name, field));
  return value;
}

}  // namespace e2egs::host
