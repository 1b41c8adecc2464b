#include "host/io/gaussian_ply.hpp"

#include "host/geometry/numeric_text.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

namespace e2egs::host {
namespace {

static_assert(std::endian::native == std::endian::little, "the PLY reader and writer assume a little-endian host");

// GaussianParams' fields in struct order, and the PLY property read into each. f_dc is averaged
// from three properties, so it is handled apart.
constexpr std::array<const char*, 11> kFieldProperties = {"x",       "y",       "z",     "scale_0", "scale_1", "scale_2",
                                                          "rot_0",   "rot_1",   "rot_2", "rot_3",   "opacity"};
constexpr std::array<const char*, 3> kDcProperties = {"f_dc_0", "f_dc_1", "f_dc_2"};

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> parse_type(std::string_view name) {
  static constexpr std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::Int8},     {"int8", PlyType::Int8},      {"uchar", PlyType::UInt8},   {"uint8", PlyType::UInt8},
      {"short", PlyType::Int16},   {"int16", PlyType::Int16},    {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},
      {"int", PlyType::Int32},     {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},   {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (const auto& [n, t] : kNames)
    if (name == n) return t;
  return std::nullopt;
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8: case PlyType::UInt8: return 1;
    case PlyType::Int16: case PlyType::UInt16: return 2;
    case PlyType::Int32: case PlyType::UInt32: case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 0;
}

template <typename T>
double load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return static_cast<double>(v);
}

double load_value(PlyType t, const char* p) {
  switch (t) {
    case PlyType::Int8: return load<int8_t>(p);
    case PlyType::UInt8: return load<uint8_t>(p);
    case PlyType::Int16: return load<int16_t>(p);
    case PlyType::UInt16: return load<uint16_t>(p);
    case PlyType::Int32: return load<int32_t>(p);
    case PlyType::UInt32: return load<uint32_t>(p);
    case PlyType::Float32: return load<float>(p);
    case PlyType::Float64: return load<double>(p);
  }
  return 0;
}

struct Property {
  std::string name;
  PlyType type = PlyType::Float32;
  bool list = false;
  size_t offset = 0;  // bytes into a binary record (scalar properties)
};

struct Element {
  std::string name;
  size_t count = 0;
  size_t line = 0;
  std::vector<Property> properties;
  size_t stride = 0;
  bool has_list = false;
};

struct Header {
  bool ascii = false;
  std::vector<Element> elements;
  size_t data_offset = 0;  // first byte after end_header's newline
  size_t lines = 0;        // header lines, so ascii data lines can be numbered
};

bool parse_count(std::string_view field, size_t& out) {
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), out);
  return ec == std::errc() && end == field.data() + field.size();
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

Header parse_header(const std::filesystem::path& path, std::string_view text) {
  if (text.substr(0, 4) != "ply\n" && text.substr(0, 5) != "ply\r\n")
    throw_in_file(path, "not a PLY file (the first line is not 'ply')");
  Header h;
  size_t pos = 0, number = 0;
  bool format_seen = false, ended = false;
  while (pos < text.size() && !ended) {
    const size_t newline = text.find('\n', pos);
    if (newline == std::string_view::npos) break;
    std::string_view line = text.substr(pos, newline - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = newline + 1;
    ++number;
    if (number == 1) continue;  // "ply", checked above
    const auto w = words(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0") throw_at_line(path, number, "expected 'format <encoding> 1.0'");
      if (w[1] == "ascii") h.ascii = true;
      else if (w[1] == "binary_big_endian") throw_at_line(path, number, "big-endian PLY is not supported");
      else if (w[1] != "binary_little_endian") throw_at_line(path, number, fmt::format("unknown format '{}'", w[1]));
      format_seen = true;
    } else if (w[0] == "element") {
      size_t count = 0;
      if (w.size() != 3 || !parse_count(w[2], count)) throw_at_line(path, number, "expected 'element <name> <count>'");
      h.elements.push_back({std::string(w[1]), count, number, {}, 0, false});
    } else if (w[0] == "property") {
      if (h.elements.empty()) throw_at_line(path, number, "property before any element");
      Element& e = h.elements.back();
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        if (!parse_type(w[2]) || !parse_type(w[3]))
          throw_at_line(path, number, fmt::format("unknown list types '{} {}'", w[2], w[3]));
        p.name = w[4];
        p.list = true;
        e.has_list = true;
      } else if (w.size() == 3) {
        const auto t = parse_type(w[1]);
        if (!t) throw_at_line(path, number, fmt::format("property '{}' has unknown type '{}'", w[2], w[1]));
        p.name = w[2];
        p.type = *t;
        p.offset = e.stride;
        e.stride += type_size(*t);
      } else {
        throw_at_line(path, number, "expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      for (const Property& q : e.properties)
        if (q.name == p.name) throw_at_line(path, number, fmt::format("property '{}' is declared twice", p.name));
      e.properties.push_back(std::move(p));
    } else if (w[0] == "end_header") {
      ended = true;
    } else {
      throw_at_line(path, number, fmt::format("unknown header keyword '{}'", w[0]));
    }
  }
  if (!ended) throw_in_file(path, "the header has no 'end_header' line");
  if (!format_seen) throw_in_file(path, "the header has no 'format' line");
  h.data_offset = pos;
  h.lines = number;
  return h;
}

// Index of each GaussianParams source property within the vertex element: fields then f_dc_0..2.
std::array<size_t, 14> required_properties(const std::filesystem::path& path, const Element& vertex) {
  std::array<size_t, 14> index{};
  for (size_t k = 0; k < 14; ++k) {
    const char* name = k < 11 ? kFieldProperties[k] : kDcProperties[k - 11];
    size_t i = 0;
    while (i < vertex.properties.size() && vertex.properties[i].name != name) ++i;
    if (i == vertex.properties.size())
      throw_at_line(path, vertex.line, fmt::format("element 'vertex' has no property '{}'", name));
    if (vertex.properties[i].list)
      throw_at_line(path, vertex.line, fmt::format("property '{}' is a list, not a number", name));
    index[k] = i;
  }
  return index;
}

// `v` in the order of kFieldProperties then kDcProperties.
shared::GaussianParams assemble(const std::array<double, 14>& v) {
  auto f = [&](size_t k) { return static_cast<float>(v[k]); };
  // Doubles hold 3 f exactly for a float f, so a replicated value averages back to itself.
  return {f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8), f(9), f(10),
          static_cast<float>((v[11] + v[12] + v[13]) / 3.0)};
}

void check_finite(const std::filesystem::path& path, size_t vertex, const std::string& property, double value) {
  if (!std::isfinite(value))
    throw_in_file(path, fmt::format("vertex {}: property '{}' is {}, not a finite number", vertex, property, value));
}

std::vector<shared::GaussianParams> read_binary(const std::filesystem::path& path, std::string_view text,
                                                const Header& h, size_t vertex_element) {
  size_t offset = h.data_offset;
  for (size_t i = 0; i < vertex_element; ++i) {
    const Element& e = h.elements[i];
    if (e.has_list)
      throw_at_line(path, e.line,
                    fmt::format("element '{}' before the vertices has a list property, which cannot be skipped",
                                e.name));
    // Compared by division: a corrupt count must not overflow the product.
    if (e.stride > 0 && e.count > (text.size() - offset) / e.stride)
      throw_in_file(path, fmt::format("truncated inside element '{}'", e.name));
    offset += e.count * e.stride;
  }
  const Element& vertex = h.elements[vertex_element];
  if (vertex.has_list) throw_at_line(path, vertex.line, "element 'vertex' has a list property");
  const auto index = required_properties(path, vertex);
  const size_t available = text.size() - offset;
  if (vertex.count > available / vertex.stride) {
    const size_t k = available / vertex.stride, within = available % vertex.stride;
    size_t p = 0;
    while (vertex.properties[p].offset + type_size(vertex.properties[p].type) <= within) ++p;
    throw_in_file(path, fmt::format("truncated: vertex {} of {} stops in property '{}' ({} bytes of vertex data, "
                                    "{} bytes a vertex)",
                                    k, vertex.count, vertex.properties[p].name, available, vertex.stride));
  }
  std::vector<shared::GaussianParams> out;
  out.reserve(vertex.count);
  for (size_t k = 0; k < vertex.count; ++k) {
    const char* record = text.data() + offset + k * vertex.stride;
    std::array<double, 14> v{};
    for (size_t j = 0; j < 14; ++j) {
      const Property& p = vertex.properties[index[j]];
      v[j] = load_value(p.type, record + p.offset);
      check_finite(path, k, p.name, v[j]);
    }
    out.push_back(assemble(v));
  }
  return out;
}

std::vector<shared::GaussianParams> read_ascii(const std::filesystem::path& path, std::string_view text,
                                               const Header& h, size_t vertex_element) {
  // One record a line, as every ascii writer lays them out; comment-free lines, counted from the
  // header so that errors give the file's own line numbers.
  size_t pos = h.data_offset, line_number = h.lines;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    size_t newline = text.find('\n', pos);
    if (newline == std::string_view::npos) newline = text.size();
    line = text.substr(pos, newline - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = newline + 1;
    ++line_number;
    return true;
  };
  std::string_view line;
  for (size_t i = 0; i < vertex_element; ++i)
    for (size_t k = 0; k < h.elements[i].count; ++k)
      if (!next_line(line)) throw_in_file(path, fmt::format("truncated inside element '{}'", h.elements[i].name));
  const Element& vertex = h.elements[vertex_element];
  if (vertex.has_list) throw_at_line(path, vertex.line, "element 'vertex' has a list property");
  const auto index = required_properties(path, vertex);
  std::vector<shared::GaussianParams> out;
  // A vertex line takes at least two bytes per value: a corrupt count cannot reserve more.
  out.reserve(std::min(vertex.count, (text.size() - std::min(pos, text.size())) / 28));
  for (size_t k = 0; k < vertex.count; ++k) {
    if (!next_line(line))
      throw_in_file(path, fmt::format("truncated: the file ends before vertex {} of {}", k, vertex.count));
    const auto w = words(line);
    if (w.size() != vertex.properties.size())
      throw_at_line(path, line_number, fmt::format("vertex {}: expected {} values, found {}", k,
                                                   vertex.properties.size(), w.size()));
    std::array<double, 14> v{};
    for (size_t j = 0; j < 14; ++j) {
      const std::string& name = vertex.properties[index[j]].name;
      if (!parse_double(w[index[j]], v[j]) || !std::isfinite(v[j]))
        throw_at_line(path, line_number, fmt::format("vertex {}: property '{}' value '{}' is not a finite number", k,
                                                     name, w[index[j]]));
    }
    out.push_back(assemble(v));
  }
  return out;
}

}  // namespace

void write_gaussian_ply(const std::filesystem::path& path, std::span<const shared::GaussianParams> gaussians) {
  std::string header = fmt::format("ply\nformat binary_little_endian 1.0\nelement vertex {}\n", gaussians.size());
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0",
                           "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    header += fmt::format("property float {}\n", name);
  header += "end_header\n";
  std::vector<float> data;
  data.reserve(gaussians.size() * 17);
  for (const shared::GaussianParams& g : gaussians)
    data.insert(data.end(), {g.mean_x, g.mean_y, g.mean_z, 0.0f, 0.0f, 0.0f, g.f_dc, g.f_dc, g.f_dc, g.opacity_logit,
                             g.log_scale_x, g.log_scale_y, g.log_scale_z, g.rot_w, g.rot_x, g.rot_y, g.rot_z});
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "wb");
    if (!f) throw_in_file(path, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fwrite(header.data(), 1, header.size(), f);
    std::fwrite(data.data(), sizeof(float), data.size(), f);
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) throw_in_file(path, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

std::vector<shared::GaussianParams> read_gaussian_ply(const std::filesystem::path& path) {
  const MappedFile file(path);
  const std::string_view text = file.text();
  const Header h = parse_header(path, text);
  size_t vertex_element = 0;
  while (vertex_element < h.elements.size() && h.elements[vertex_element].name != "vertex") ++vertex_element;
  if (vertex_element == h.elements.size()) throw_in_file(path, "the header declares no 'vertex' element");
  return h.ascii ? read_ascii(path, text, h, vertex_element) : read_binary(path, text, h, vertex_element);
}

}  // namespace e2egs::host
