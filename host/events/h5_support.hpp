#pragma once
// Shared by the HDF5 event reader and writer, and private to host/: it brings in hdf5.h, which the
// public headers keep out. RAII for hid_t, and HDF5 failures turned into InputError naming the
// file and the dataset, with HDF5's own reason ("file signature not found") appended.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace e2egs::host::h5 {

// Blosc (https://github.com/Blosc/hdf5-blosc): TUM-VIE and DSEC compress their events with it.
inline constexpr H5Z_filter_t kBloscFilter = 32001;

// Owns one HDF5 identifier of any kind (file, group, dataset, dataspace, type, property list).
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const noexcept { return id_; }
  void reset() noexcept {
    if (id_ >= 0) H5Idec_ref(id_);  // closes the object once its last reference goes
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Once per process: silences HDF5's printing of its error stack to stderr (every failure becomes
// an InputError instead) and, unless HDF5_PLUGIN_PATH is set, adds Debian's filter-plugin folder
// to the search path so Blosc-compressed files open without any setup.
void init();

// "<file>: <what> (<HDF5's innermost reason>)"; clears HDF5's error stack.
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what);

// An identifier from HDF5, or fail(file, what) when the call returned a negative one.
Handle checked(hid_t id, const std::filesystem::path& file, const std::string& what);
void check(herr_t status, const std::filesystem::path& file, const std::string& what);

// "uint16", "int64", "float32", "enum(int8)", ...: how a stored type is named in messages.
std::string type_name(hid_t type);

// Human-readable filter pipeline of a dataset ("blosc", "deflate+shuffle", "none"); throws when a
// filter in it cannot be loaded, naming the filter and how to get it.
std::string check_filters(hid_t dataset, const std::filesystem::path& file, const std::string& name);

// Where a 1-D dataset's chunks are Blosc-compressed.
struct BloscLayout {
  uint64_t chunk = 0;       // elements per chunk; 0 when the dataset is not Blosc-compressed
  unsigned filter_bit = 0;  // Blosc's bit in a chunk's filter mask (set: that chunk is stored raw)
  size_t element_size = 0;  // bytes per stored element
};
BloscLayout blosc_layout(hid_t dataset, const std::filesystem::path& file, const std::string& name);

// The Blosc decoder trusts the sizes in each chunk's 16-byte header and crashes on a corrupted one,
// so the chunks holding [first, first + count) are checked against their stored size first.
void check_blosc_chunks(hid_t dataset, const BloscLayout& layout, uint64_t first, uint64_t count,
                        const std::filesystem::path& file, const std::string& name, std::vector<unsigned char>& scratch);

// A 1-D dataset slab [first, first + count) read into `out` as `memory_type`, or written from it.
void read_slab(hid_t dataset, hid_t memory_type, uint64_t first, uint64_t count, void* out,
               const std::filesystem::path& file, const std::string& name);
void write_slab(hid_t dataset, hid_t memory_type, uint64_t first, uint64_t count, const void* in,
                const std::filesystem::path& file, const std::string& name);

}  // namespace e2egs::host::h5
