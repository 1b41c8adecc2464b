#include "host/events/npy_format.hpp"

#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cstring>

namespace e2egs::host {
namespace {

constexpr std::string_view kMagic = "\x93NUMPY";

// A cursor over the header's dict literal, accepting the subset of Python syntax NumPy writes
// (and a little slack: either quote, any spacing, trailing commas).
struct DictParser {
  std::string_view text;
  const std::filesystem::path& file;
  size_t pos = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw_in_file(file, fmt::format("npy header: {} (at character {} of the header dict)", what, pos));
  }
  void skip_space() {
    while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\n' || text[pos] == '\r'))
      ++pos;
  }
  bool accept(char c) {
    skip_space();
    if (pos < text.size() && text[pos] == c) {
      ++pos;
      return true;
    }
    return false;
  }
  void expect(char c, const char* what) {
    if (!accept(c)) fail(fmt::format("expected {}", what));
  }
  std::string string_literal() {
    skip_space();
    if (pos >= text.size() || (text[pos] != '\'' && text[pos] != '"')) fail("expected a quoted string");
    const char quote = text[pos++];
    const size_t end = text.find(quote, pos);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string s(text.substr(pos, end - pos));
    pos = end + 1;
    return s;
  }
  bool boolean() {
    skip_space();
    for (auto [word, value] : {std::pair{std::string_view("True"), true}, std::pair{std::string_view("False"), false}})
      if (text.substr(pos, word.size()) == word) {
        pos += word.size();
        return value;
      }
    fail("fortran_order is not True or False");
  }
  std::vector<uint64_t> tuple() {
    expect('(', "'(' starting the shape tuple");
    std::vector<uint64_t> dims;
    while (!accept(')')) {
      skip_space();
      uint64_t value = 0;
      const auto [end, ec] = std::from_chars(text.data() + pos, text.data() + text.size(), value);
      if (ec != std::errc() || end == text.data() + pos) fail("shape holds something other than non-negative integers");
      pos = static_cast<size_t>(end - text.data());
      dims.push_back(value);
      if (dims.size() > 32) fail("shape has more than 32 dimensions");
      if (!accept(',')) {
        expect(')', "',' or ')' in the shape tuple");
        break;
      }
    }
    return dims;
  }
};

uint32_t little_endian(std::string_view bytes, size_t offset, size_t size) {
  uint32_t value = 0;
  for (size_t i = 0; i < size; ++i) value |= uint32_t{static_cast<uint8_t>(bytes[offset + i])} << (8 * i);
  return value;
}

}  // namespace

NpyHeader parse_npy_header(std::string_view bytes, const std::filesystem::path& file) {
  if (bytes.size() < 10 || bytes.substr(0, kMagic.size()) != kMagic)
    throw_in_file(file, "not an npy file (no \\x93NUMPY magic at the start)");
  NpyHeader h;
  h.major_version = static_cast<uint8_t>(bytes[6]);
  if (h.major_version < 1 || h.major_version > 3)
    throw_in_file(file, fmt::format("npy header: format version {}.{} is not 1.0, 2.0 or 3.0", h.major_version,
                                    static_cast<uint8_t>(bytes[7])));
  const size_t length_size = h.major_version == 1 ? 2 : 4;
  if (bytes.size() < 8 + length_size) throw_in_file(file, "npy header: truncated before the header length");
  const size_t length = little_endian(bytes, 8, length_size);
  h.data_offset = 8 + length_size + length;
  if (h.data_offset > bytes.size())
    throw_in_file(file, fmt::format("npy header: truncated: declares {} header bytes, the file holds {}", length,
                                    bytes.size() - 8 - length_size));

  DictParser p{bytes.substr(8 + length_size, length), file};
  bool has_descr = false, has_order = false, has_shape = false;
  p.expect('{', "'{' starting the header dict");
  while (!p.accept('}')) {
    const std::string key = p.string_literal();
    p.expect(':', "':' after a key");
    if (key == "descr" && !has_descr) {
      h.descr = p.string_literal();
      has_descr = true;
    } else if (key == "fortran_order" && !has_order) {
      h.fortran_order = p.boolean();
      has_order = true;
    } else if (key == "shape" && !has_shape) {
      h.shape = p.tuple();
      has_shape = true;
    } else {
      p.fail(fmt::format("unexpected or repeated key '{}'", key));
    }
    if (!p.accept(',')) {
      p.expect('}', "',' or '}' in the header dict");
      break;
    }
  }
  if (!has_descr || !has_order || !has_shape)
    throw_in_file(file, fmt::format("npy header: missing key '{}'", !has_descr ? "descr" : !has_order ? "fortran_order" : "shape"));
  return h;
}

std::string make_npy_header(std::string_view descr, const std::vector<uint64_t>& shape) {
  std::string dims;
  for (size_t i = 0; i < shape.size(); ++i) dims += fmt::format("{}{}", i ? ", " : "", shape[i]);
  if (shape.size() == 1) dims += ',';  // Python's one-element tuple
  std::string dict = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}", descr, dims);
  const bool v2 = dict.size() + 1 + 10 > 65535;
  const size_t prefix = v2 ? 12 : 10;
  dict.append((64 - (prefix + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string header(kMagic);
  header += static_cast<char>(v2 ? 2 : 1);
  header += '\0';
  for (size_t i = 0; i < (v2 ? 4u : 2u); ++i) header += static_cast<char>((dict.size() >> (8 * i)) & 0xFF);
  return header + dict;
}

}  // namespace e2egs::host
