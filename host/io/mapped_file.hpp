#pragma once
// A read-only memory map of a whole file; text readers parse straight from it.

#include <filesystem>
#include <string_view>

namespace e2egs::host {

class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);  // throws InputError naming the file
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view text() const noexcept { return {data_, size_}; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  const char* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace e2egs::host
