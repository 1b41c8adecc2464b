#include "host/io/input_error.hpp"

#include <fmt/format.h>

namespace e2egs::host {

void throw_at_line(const std::filesystem::path& file, size_t line, const std::string& what) {
  throw InputError(fmt::format("{}:{}: {}", file.string(), line, what));
}

void throw_in_file(const std::filesystem::path& file, const std::string& what) {
  throw InputError(fmt::format("{}: {}", file.string(), what));
}

}  // namespace e2egs::host
