#pragma once
// Reading a user's JSON file strictly: every error names the file and the key path that reached
// the bad value ("value0.intrinsics[1].fx", "ate.se3.rmse"), as InputError.

#include "host/io/input_error.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace e2egs::host {

// The document in `file`; InputError for a file that cannot be read or is not valid JSON.
nlohmann::json read_json_file(const std::filesystem::path& file);

// A JSON value and the key path that reached it. Holds references: the file and the document
// outlive it.
class JsonNode {
 public:
  JsonNode(const std::filesystem::path& file, const nlohmann::json& value, std::string path = {})
      : file_(file), value_(value), path_(std::move(path)) {}

  // The member `key`; a missing key, or a value that is no object, fails.
  JsonNode operator[](const char* key) const;
  // Element i; a value that is no array, or too short, fails.
  JsonNode operator[](size_t i) const;
  // Whether this is an object holding `key`.
  bool has(const char* key) const { return value_.is_object() && value_.contains(key); }
  bool is_null() const { return value_.is_null(); }
  bool is_object() const { return value_.is_object(); }

  double number() const;  // finite
  int64_t integer() const;
  uint32_t positive_integer(uint32_t max) const;  // in [1, max]
  std::string string() const;

  const std::string& path() const noexcept { return path_; }
  [[noreturn]] void fail(const std::string& what) const { throw_in_file(file_, what); }

 private:
  const std::filesystem::path& file_;
  const nlohmann::json& value_;
  std::string path_;
};

}  // namespace e2egs::host
