#include "host/io/staged_folder.hpp"

#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"

#include <unistd.h>

#include <fmt/format.h>

#include <system_error>

namespace e2egs::host {
namespace fs = std::filesystem;

namespace {
// "out/" and "." have no file name to build the staging name from.
fs::path named(const fs::path& folder) {
  fs::path p = fs::absolute(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}
}  // namespace

void check_output_folder(const fs::path& folder, bool overwrite) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(folder, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) throw_in_file(folder, "exists and is not a folder");
    if (!overwrite && !fs::is_empty(folder, ec))
      throw_in_file(folder, "exists and is not empty (pass --force to replace it)");
  }
  check_parent_writable(named(folder));
}

void write_folder_atomically(const fs::path& folder, bool overwrite,
                             const std::function<void(const fs::path& staging)>& writer) {
  check_output_folder(folder, overwrite);
  const fs::path target = named(folder);
  const fs::path staging = target.parent_path() / fmt::format(".{}.tmp-{}", target.filename().string(), ::getpid());
  std::error_code ec;
  fs::remove_all(staging, ec);
  try {
    fs::create_directory(staging);
    writer(staging);
    if (fs::exists(fs::symlink_status(target, ec))) fs::remove_all(target);
    fs::rename(staging, target);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(staging, ec);
    throw_in_file(folder, fmt::format("cannot write the folder: {}", e.code().message()));
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace e2egs::host
