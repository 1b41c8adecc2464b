#include "host/io/atomic_write.hpp"

#include "host/io/input_error.hpp"

#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace e2egs::host {

void check_writable(const std::filesystem::path& target) {
  std::error_code ec;
  if (std::filesystem::is_directory(target, ec)) throw_in_file(target, "is a directory, not an output file");
  check_parent_writable(target);
}

void check_parent_writable(const std::filesystem::path& target) {
  std::error_code ec;
  std::filesystem::path folder = target.parent_path();
  if (folder.empty()) folder = ".";
  if (!std::filesystem::is_directory(folder, ec))
    throw_in_file(target, fmt::format("output folder '{}' does not exist", folder.string()));
  if (::access(folder.c_str(), W_OK) != 0)
    throw_in_file(target, fmt::format("output folder '{}' is not writable: {}", folder.string(), std::strerror(errno)));
}

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& writer) {
  check_writable(target);
  const std::filesystem::path temporary =
      target.parent_path() /
      fmt::format(".{}.tmp-{}{}", target.stem().string(), ::getpid(), target.extension().string());
  try {
    writer(temporary);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(temporary, target, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw_in_file(target, "cannot move the finished file into place: " + ec.message());
  }
}

}  // namespace e2egs::host
