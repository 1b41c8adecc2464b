#include "host/events/h5_support.hpp"

#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <mutex>
#include <vector>

#ifndef E2EGS_HDF5_PLUGIN_DIR
#define E2EGS_HDF5_PLUGIN_DIR "/usr/lib/x86_64-linux-gnu/hdf5/serial/plugins"
#endif

namespace e2egs::host::h5 {
namespace {

bool plugin_path_listed(const std::string& folder) {
  unsigned count = 0;
  if (H5PLsize(&count) < 0) return false;
  for (unsigned i = 0; i < count; ++i) {
    char buffer[4096] = {};
    if (H5PLget(i, buffer, sizeof buffer) > 0 && folder == buffer) return true;
  }
  return false;
}

herr_t keep_innermost(unsigned n, const H5E_error2_t* error, void* reason) {
  // The walk runs from the innermost call outwards; the first entry says what actually went wrong.
  if (n == 0 && error->desc) *static_cast<std::string*>(reason) = error->desc;
  return 0;
}

std::string pop_reason() {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, keep_innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

}  // namespace

void init() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    // HDF5 reads HDF5_PLUGIN_PATH itself; a user who set it chose their plugins.
    if (!std::getenv("HDF5_PLUGIN_PATH") && !plugin_path_listed(E2EGS_HDF5_PLUGIN_DIR))
      H5PLappend(E2EGS_HDF5_PLUGIN_DIR);
  });
}

void fail(const std::filesystem::path& file, const std::string& what) {
  const std::string reason = pop_reason();
  throw_in_file(file, reason.empty() ? what : fmt::format("{} ({})", what, reason));
}

Handle checked(hid_t id, const std::filesystem::path& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return Handle(id);
}

void check(herr_t status, const std::filesystem::path& file, const std::string& what) {
  if (status < 0) fail(file, what);
}

std::string type_name(hid_t type) {
  const size_t bits = H5Tget_size(type) * 8;
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: return fmt::format("{}int{}", H5Tget_sign(type) == H5T_SGN_NONE ? "u" : "", bits);
    case H5T_FLOAT: return fmt::format("float{}", bits);
    case H5T_ENUM: {
      Handle base(H5Tget_super(type));
      return base.get() < 0 ? "enum" : fmt::format("enum({})", type_name(base.get()));
    }
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    default: return "non-numeric";
  }
}

std::string check_filters(hid_t dataset, const std::filesystem::path& file, const std::string& name) {
  Handle plist = checked(H5Dget_create_plist(dataset), file, fmt::format("dataset {}: cannot read its layout", name));
  const int count = H5Pget_nfilters(plist.get());
  if (count < 0) fail(file, fmt::format("dataset {}: cannot read its filter pipeline", name));
  std::string pipeline;
  for (int i = 0; i < count; ++i) {
    unsigned flags = 0, config = 0;
    size_t values = 0;
    char filter_name[64] = {};
    const H5Z_filter_t id =
        H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &values, nullptr, sizeof filter_name, filter_name, &config);
    if (id < 0) fail(file, fmt::format("dataset {}: cannot read filter {} of its pipeline", name, i));
    const std::string label = filter_name[0] ? std::string(filter_name) : fmt::format("filter {}", id);
    if (H5Zfilter_avail(id) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      if (id == kBloscFilter)
        throw_in_file(file, fmt::format("dataset {} is compressed with the Blosc filter (HDF5 filter {}), which is not "
                                        "available: install hdf5-filter-plugin-blosc-serial or set HDF5_PLUGIN_PATH "
                                        "to a folder holding the Blosc plugin",
                                        name, id));
      throw_in_file(file, fmt::format("dataset {} needs HDF5 filter {} ('{}'), which is not available: set "
                                      "HDF5_PLUGIN_PATH to a folder holding its plugin",
                                      name, id, label));
    }
    pipeline += (pipeline.empty() ? "" : "+") + label;
  }
  return pipeline.empty() ? "none" : pipeline;
}

BloscLayout blosc_layout(hid_t dataset, const std::filesystem::path& file, const std::string& name) {
  BloscLayout layout;
  Handle plist = checked(H5Dget_create_plist(dataset), file, fmt::format("dataset {}: cannot read its layout", name));
  if (H5Pget_layout(plist.get()) != H5D_CHUNKED) return layout;
  const int count = H5Pget_nfilters(plist.get());
  for (int i = 0; i < count; ++i) {
    unsigned flags = 0, config = 0;
    size_t values = 0;
    if (H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &values, nullptr, 0, nullptr, &config) != kBloscFilter)
      continue;
    hsize_t chunk = 0;
    Handle type = checked(H5Dget_type(dataset), file, fmt::format("dataset {}: cannot read its type", name));
    if (H5Pget_chunk(plist.get(), 1, &chunk) != 1 || chunk == 0)
      throw_in_file(file, fmt::format("dataset {}: unreadable chunk shape", name));
    layout = {chunk, static_cast<unsigned>(i), H5Tget_size(type.get())};
  }
  return layout;
}

void check_blosc_chunks(hid_t dataset, const BloscLayout& layout, uint64_t first, uint64_t count,
                        const std::filesystem::path& file, const std::string& name, std::vector<unsigned char>& scratch) {
  if (layout.chunk == 0 || count == 0) return;
  const uint64_t expected = layout.chunk * layout.element_size;
  auto le32 = [&](size_t at) {
    return uint32_t{scratch[at]} | uint32_t{scratch[at + 1]} << 8 | uint32_t{scratch[at + 2]} << 16 |
           uint32_t{scratch[at + 3]} << 24;
  };
  for (uint64_t c = first / layout.chunk; c <= (first + count - 1) / layout.chunk; ++c) {
    const hsize_t offset = c * layout.chunk;
    unsigned mask = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    check(H5Dget_chunk_info_by_coord(dataset, &offset, &mask, &address, &size), file,
          fmt::format("dataset {}: cannot locate the chunk at element {}", name, offset));
    if (size == 0 || (mask >> layout.filter_bit) & 1) continue;  // unwritten (fill value), or stored raw
    auto corrupt = [&](const std::string& why) {
      throw_in_file(file, fmt::format("dataset {}: the Blosc chunk at element {} is corrupt ({})", name, offset, why));
    };
    // Blosc never grows data by more than its 16-byte header.
    if (size < 16 || size > expected + 16) corrupt(fmt::format("{} bytes stored for {} bytes of data", size, expected));
    scratch.resize(size);
    uint32_t filters = 0;
    check(H5Dread_chunk(dataset, H5P_DEFAULT, &offset, &filters, scratch.data()), file,
          fmt::format("dataset {}: cannot read the chunk at element {}", name, offset));
    const uint32_t nbytes = le32(4), block = le32(8), cbytes = le32(12);
    if (nbytes != expected || cbytes != size || block == 0 || block > nbytes)
      corrupt(fmt::format("its header says {} bytes in blocks of {}, {} compressed; the chunk holds {}, {} stored",
                          nbytes, block, cbytes, expected, size));
  }
}

namespace {

// File and memory dataspaces selecting [first, first + count) of a 1-D dataset.
std::pair<Handle, Handle> slab_spaces(hid_t dataset, uint64_t first, uint64_t count, const std::filesystem::path& file,
                                      const std::string& name) {
  Handle file_space = checked(H5Dget_space(dataset), file, fmt::format("dataset {}: cannot read its shape", name));
  const hsize_t start = first, length = count;
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &length, nullptr), file,
        fmt::format("dataset {}: cannot select elements [{}, {})", name, first, first + count));
  Handle memory_space = checked(H5Screate_simple(1, &length, nullptr), file, "cannot create a dataspace");
  return {std::move(file_space), std::move(memory_space)};
}

}  // namespace

void read_slab(hid_t dataset, hid_t memory_type, uint64_t first, uint64_t count, void* out,
               const std::filesystem::path& file, const std::string& name) {
  if (count == 0) return;
  auto [file_space, memory_space] = slab_spaces(dataset, first, count, file, name);
  check(H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out), file,
        fmt::format("dataset {}: cannot read elements [{}, {})", name, first, first + count));
}

void write_slab(hid_t dataset, hid_t memory_type, uint64_t first, uint64_t count, const void* in,
                const std::filesystem::path& file, const std::string& name) {
  if (count == 0) return;
  auto [file_space, memory_space] = slab_spaces(dataset, first, count, file, name);
  check(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, in), file,
        fmt::format("dataset {}: cannot write elements [{}, {})", name, first, first + count));
}

}  // namespace e2egs::host::h5
