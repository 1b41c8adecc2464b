// Writer of the TUM-VIE / DSEC event layout (see tumvie_h5.hpp); the simulator's --format h5 and
// the tests' fixtures go through it.

#include "host/events/h5_support.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace e2egs::host {
namespace {

using h5::Handle;

constexpr uint64_t kBlock = 1u << 18;

// hdf5-blosc's parameters: slots 0-3 are filled in by the filter itself (versions, type size,
// chunk size); then compression level, shuffle, compressor (1 = LZ4: fast to decode, and what
// the filter's users typically pick).
constexpr unsigned kBloscParameters[7] = {0, 0, 0, 0, 5, 1, 1};

void check_stream(const std::filesystem::path& file, const EventStream& e) {
  if (e.x.size() != e.size() || e.y.size() != e.size() || e.p.size() != e.size())
    throw_in_file(file, fmt::format("cannot write: event columns disagree in length (t {}, x {}, y {}, p {})", e.size(),
                                    e.x.size(), e.y.size(), e.p.size()));
  for (size_t i = 0; i < e.size(); ++i) {
    if (!std::isfinite(e.t[i]) || (i > 0 && e.t[i] < e.t[i - 1]))
      throw_in_file(file, fmt::format("cannot write: event {} has t = {} s, not finite or out of time order", i, e.t[i]));
    if (e.p[i] != 1 && e.p[i] != -1)
      throw_in_file(file, fmt::format("cannot write: event {} has polarity {}, not +1 or -1", i, e.p[i]));
  }
}

Handle create_dataset(hid_t parent, const char* name, hid_t type, uint64_t length, const H5WriteOptions& options,
                      const std::filesystem::path& file) {
  const hsize_t dims = length;
  const hsize_t chunk = std::clamp<hsize_t>(length, 1, std::max<uint32_t>(options.chunk_events, 1));
  Handle space = h5::checked(H5Screate_simple(1, &dims, nullptr), file, "cannot create a dataspace");
  Handle plist = h5::checked(H5Pcreate(H5P_DATASET_CREATE), file, "cannot create a property list");
  h5::check(H5Pset_chunk(plist.get(), 1, &chunk), file, fmt::format("dataset {}: cannot set chunks", name));
  H5Pset_obj_track_times(plist.get(), 0);  // no modification times: the same events give the same bytes
  if (options.compress)
    // Optional, as h5py and PyTables set it: Blosc declines chunks it cannot shrink (random
    // coordinates in a small chunk), and HDF5 then stores those chunks as they are.
    h5::check(H5Pset_filter(plist.get(), h5::kBloscFilter, H5Z_FLAG_OPTIONAL, 7, kBloscParameters), file,
              fmt::format("dataset {}: cannot add the Blosc filter", name));
  return h5::checked(H5Dcreate2(parent, name, type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), file,
                     fmt::format("cannot create dataset {}", name));
}

void write_file(const std::filesystem::path& target, const std::filesystem::path& temporary, const EventStream& e,
                const std::vector<int64_t>& us, const H5WriteOptions& options) {
  // The 1.10 file format checksums every piece of metadata (superblock, object headers, the chunk
  // index), so a corrupted file is refused by HDF5 instead of misparsed; h5py and HDF5 >= 1.10 read it.
  Handle access = h5::checked(H5Pcreate(H5P_FILE_ACCESS), target, "cannot create a property list");
  h5::check(H5Pset_libver_bounds(access.get(), H5F_LIBVER_V110, H5F_LIBVER_V110), target,
            "cannot select the HDF5 1.10 file format");
  Handle creation = h5::checked(H5Pcreate(H5P_FILE_CREATE), target, "cannot create a property list");
  H5Pset_obj_track_times(creation.get(), 0);  // of the root group; see create_dataset
  Handle file = h5::checked(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, creation.get(), access.get()), target,
                            "cannot create the HDF5 file");
  Handle group_plist = h5::checked(H5Pcreate(H5P_GROUP_CREATE), target, "cannot create a property list");
  H5Pset_obj_track_times(group_plist.get(), 0);
  Handle group = h5::checked(H5Gcreate2(file.get(), "events", H5P_DEFAULT, group_plist.get(), H5P_DEFAULT), target,
                             "cannot create group /events");
  const uint64_t n = e.size();
  Handle x = create_dataset(group.get(), "x", H5T_STD_U16LE, n, options, target);
  Handle y = create_dataset(group.get(), "y", H5T_STD_U16LE, n, options, target);
  Handle t = create_dataset(group.get(), "t", H5T_STD_I64LE, n, options, target);
  Handle p = create_dataset(group.get(), "p", H5T_STD_U8LE, n, options, target);
  h5::write_slab(x.get(), H5T_NATIVE_UINT16, 0, n, e.x.data(), target, "/events/x");
  h5::write_slab(y.get(), H5T_NATIVE_UINT16, 0, n, e.y.data(), target, "/events/y");
  h5::write_slab(t.get(), H5T_NATIVE_INT64, 0, n, us.data(), target, "/events/t");
  std::vector<uint8_t> polarity;
  for (uint64_t done = 0; done < n; done += kBlock) {
    const uint64_t count = std::min(kBlock, n - done);
    polarity.resize(count);
    for (uint64_t i = 0; i < count; ++i) polarity[i] = e.p[done + i] > 0 ? 1 : 0;
    h5::write_slab(p.get(), H5T_NATIVE_UINT8, done, count, polarity.data(), target, "/events/p");
  }

  // ms_to_idx[k]: the first event with stored t >= k ms, for every millisecond up to the last event.
  std::vector<uint64_t> ms_to_idx;
  if (n > 0 && us.back() >= 0) {
    ms_to_idx.resize(static_cast<size_t>(us.back() / 1000 + 1));
    uint64_t index = 0;
    for (size_t k = 0; k < ms_to_idx.size(); ++k) {
      while (index < n && us[index] < static_cast<int64_t>(k) * 1000) ++index;
      ms_to_idx[k] = index;
    }
  }
  Handle ms = create_dataset(file.get(), "ms_to_idx", H5T_STD_U64LE, ms_to_idx.size(), {.compress = false}, target);
  h5::write_slab(ms.get(), H5T_NATIVE_UINT64, 0, ms_to_idx.size(), ms_to_idx.data(), target, "/ms_to_idx");

  if (options.t_offset_us) {
    Handle scalar = h5::checked(H5Screate(H5S_SCALAR), target, "cannot create a dataspace");
    Handle plist = h5::checked(H5Pcreate(H5P_DATASET_CREATE), target, "cannot create a property list");
    H5Pset_obj_track_times(plist.get(), 0);
    Handle offset = h5::checked(
        H5Dcreate2(file.get(), "t_offset", H5T_STD_I64LE, scalar.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), target,
        "cannot create dataset /t_offset");
    h5::check(H5Dwrite(offset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &*options.t_offset_us), target,
              "cannot write dataset /t_offset");
  }
  h5::check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), target, "cannot flush the HDF5 file");
}

}  // namespace

void write_tumvie_events(const std::filesystem::path& file, const EventStream& events, const H5WriteOptions& options) {
  h5::init();
  check_stream(file, events);
  if (options.compress && H5Zfilter_avail(h5::kBloscFilter) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw_in_file(file, fmt::format("cannot write Blosc-compressed events: the Blosc filter (HDF5 filter {}) is not "
                                    "available (install hdf5-filter-plugin-blosc-serial or set HDF5_PLUGIN_PATH), or "
                                    "ask for uncompressed output",
                                    h5::kBloscFilter));
  }
  const int64_t offset = options.t_offset_us.value_or(0);
  std::vector<int64_t> us(events.size());
  for (size_t i = 0; i < events.size(); ++i) {
    const double value = std::round(events.t[i] * 1e6);
    if (!(std::abs(value) < 9e18) || __builtin_sub_overflow(static_cast<int64_t>(value), offset, &us[i]))
      throw_in_file(file, fmt::format("cannot write: event {} at t = {} s does not fit int64 microseconds", i, events.t[i]));
  }
  write_atomically(file, [&](const std::filesystem::path& temporary) { write_file(file, temporary, events, us, options); });
}

}  // namespace e2egs::host
