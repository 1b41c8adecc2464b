#pragma once
// The NumPy .npy container (format versions 1.0, 2.0 and 3.0): a magic string, a little-endian
// header length, then a Python dict literal {'descr': ..., 'fortran_order': ..., 'shape': (...)}
// padded so that the data starts on a 64-byte boundary. Parsed here without Python or cnpy.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace e2egs::host {

struct NpyHeader {
  int major_version = 1;
  std::string descr;  // e.g. "<f8"
  bool fortran_order = false;
  std::vector<uint64_t> shape;
  size_t data_offset = 0;  // bytes before the array data
};

// Throws InputError "<file>: npy header: ..." naming the field at fault.
NpyHeader parse_npy_header(std::string_view bytes, const std::filesystem::path& file);

// Magic, version 1.0 (2.0 if the dict does not fit 65535 bytes) and the padded dict.
std::string make_npy_header(std::string_view descr, const std::vector<uint64_t>& shape);

}  // namespace e2egs::host
