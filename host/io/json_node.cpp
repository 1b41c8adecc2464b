#include "host/io/json_node.hpp"

#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <cmath>

namespace e2egs::host {

using nlohmann::json;

json read_json_file(const std::filesystem::path& file) {
  const MappedFile mapped(file);
  try {
    return json::parse(mapped.text().begin(), mapped.text().end());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number too large for a double
    throw_in_file(file, fmt::format("not valid JSON: {}", e.what()));
  }
}

JsonNode JsonNode::operator[](const char* key) const {
  const std::string path = path_.empty() ? key : path_ + "." + key;
  if (!value_.is_object())
    fail(fmt::format("{} is not an object, so key '{}' is missing", path_.empty() ? "the document" : "'" + path_ + "'",
                     path));
  const auto it = value_.find(key);
  if (it == value_.end()) fail(fmt::format("missing key '{}'", path));
  return JsonNode(file_, *it, path);
}

JsonNode JsonNode::operator[](size_t i) const {
  const std::string path = fmt::format("{}[{}]", path_, i);
  if (!value_.is_array()) fail(fmt::format("'{}' is not an array", path_));
  if (i >= value_.size()) fail(fmt::format("missing key '{}': '{}' has {} entries", path, path_, value_.size()));
  return JsonNode(file_, value_[i], path);
}

double JsonNode::number() const {
  if (!value_.is_number()) fail(fmt::format("'{}' is not a number", path_));
  const double v = value_.get<double>();
  if (!std::isfinite(v)) fail(fmt::format("'{}' is not finite", path_));
  return v;
}

int64_t JsonNode::integer() const {
  if (!value_.is_number_integer() || (value_.is_number_unsigned() && value_.get<uint64_t>() > uint64_t{INT64_MAX}))
    fail(fmt::format("'{}' is not an integer", path_));
  return value_.get<int64_t>();
}

uint32_t JsonNode::positive_integer(uint32_t max) const {
  if (!value_.is_number_integer() || value_.get<int64_t>() < 1 || value_.get<int64_t>() > int64_t{max})
    fail(fmt::format("'{}' is not an integer in [1, {}]", path_, max));
  return static_cast<uint32_t>(value_.get<int64_t>());
}

std::string JsonNode::string() const {
  if (!value_.is_string()) fail(fmt::format("'{}' is not a string", path_));
  return value_.get<std::string>();
}

}  // namespace e2egs::host
