#pragma once
// Bad input from a user's file or flag: the message names the file and the line, index, field or
// key, and the CLI prints it on one line and exits non-zero.

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace e2egs::host {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "<file>:<line>: <what>"
[[noreturn]] void throw_at_line(const std::filesystem::path& file, size_t line, const std::string& what);
// "<file>: <what>"
[[noreturn]] void throw_in_file(const std::filesystem::path& file, const std::string& what);

}  // namespace e2egs::host
