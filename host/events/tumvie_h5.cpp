#include "host/events/tumvie_h5.hpp"

#include "host/events/h5_support.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <vector>

namespace e2egs::host {
namespace {

using h5::Handle;

// Events converted per HDF5 read: large enough to amortise the per-call cost, small enough that
// the widened temporaries stay in cache.
constexpr uint64_t kBlock = 1u << 18;
// Far beyond any recording (TUM-VIE's longest holds ~2e9); a corrupt shape claiming more is
// reported instead of attempted.
constexpr uint64_t kMaxEvents = uint64_t{1} << 36;

struct Column {
  std::string name;
  Handle dataset;
  Handle type;  // as stored
  uint64_t length = 0;
  bool direct = false;  // unsigned of at most 16 bits: read straight into uint16 without range checks
  h5::BloscLayout blosc;
};

bool link_exists(hid_t file, const std::string& path) {
  // H5Lexists fails, rather than answering false, when a parent group is missing.
  for (size_t slash = path.find('/', 1);; slash = path.find('/', slash + 1)) {
    const std::string prefix = path.substr(0, slash);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    if (slash == std::string::npos) return true;
  }
}

Column open_column(hid_t file, const std::filesystem::path& path, const std::string& name, bool scalar = false) {
  if (!link_exists(file, name))
    throw_in_file(path, fmt::format("missing dataset {} (a TUM-VIE/DSEC event file holds /events/x, /events/y, "
                                    "/events/t, /events/p and /ms_to_idx)",
                                    name));
  Column c;
  c.name = name;
  c.dataset = h5::checked(H5Dopen2(file, name.c_str(), H5P_DEFAULT), path, fmt::format("cannot open dataset {}", name));
  c.type = h5::checked(H5Dget_type(c.dataset.get()), path, fmt::format("dataset {}: cannot read its type", name));
  Handle space = h5::checked(H5Dget_space(c.dataset.get()), path, fmt::format("dataset {}: cannot read its shape", name));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[H5S_MAX_RANK] = {};
  if (rank < 0 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0)
    h5::fail(path, fmt::format("dataset {}: cannot read its shape", name));
  if (scalar ? H5Sget_simple_extent_npoints(space.get()) != 1 : rank != 1)
    throw_in_file(path, fmt::format("dataset {} has {} dimensions; expected {}", name, rank, scalar ? "one value" : "1"));
  c.length = scalar ? 1 : dims[0];
  const H5T_class_t cls = H5Tget_class(c.type.get());
  const bool byte_enum = cls == H5T_ENUM && H5Tget_size(c.type.get()) == 1;  // h5py stores bool as enum(int8)
  if (cls != H5T_INTEGER && !(byte_enum && name == "/events/p"))
    throw_in_file(path, fmt::format("dataset {} has type {}; expected integers", name, h5::type_name(c.type.get())));
  c.direct = cls == H5T_INTEGER && H5Tget_sign(c.type.get()) == H5T_SGN_NONE && H5Tget_size(c.type.get()) <= 2;
  if (!scalar) c.blosc = h5::blosc_layout(c.dataset.get(), path, name);
  return c;
}

}  // namespace

struct TumVieEventFile::Impl {
  std::filesystem::path path;
  std::optional<SensorSize> sensor;
  Handle file;
  Column x, y, t, p;
  Handle p_memory_type;
  std::vector<uint64_t> ms_to_idx;
  H5EventsInfo info;
  mutable std::vector<unsigned char> scratch;  // raw chunks under check

  void read(const Column& c, hid_t memory_type, uint64_t first, uint64_t count, void* out) const {
    h5::check_blosc_chunks(c.dataset.get(), c.blosc, first, count, path, c.name, scratch);
    h5::read_slab(c.dataset.get(), memory_type, first, count, out, path, c.name);
  }

  int64_t raw_t(uint64_t index) const {
    int64_t value = 0;
    read(t, H5T_NATIVE_INT64, index, 1, &value);
    return value;
  }

  double seconds(int64_t raw, uint64_t index) const {
    int64_t us;
    if (__builtin_add_overflow(raw, info.t_offset_us, &us))
      throw_in_file(path, fmt::format("dataset /events/t: index {}: t {} + /t_offset {} overflows int64", index, raw,
                                      info.t_offset_us));
    return static_cast<double>(us) / 1e6;  // the same double as the decimal µs time parsed from text
  }

  void read_coordinates(const Column& c, uint64_t first, uint64_t count, uint16_t* out, uint32_t limit, char axis,
                        std::vector<int64_t>& wide) const {
    if (c.direct) {
      read(c, H5T_NATIVE_UINT16, first, count, out);
    } else {
      // HDF5 clips out-of-range values on conversion; read wide so that -1 is not taken for 0.
      wide.resize(count);
      read(c, H5T_NATIVE_INT64, first, count, wide.data());
      for (uint64_t i = 0; i < count; ++i) {
        if (wide[i] < 0 || wide[i] > 65535)
          throw_in_file(path, fmt::format("dataset {}: index {}: {} = {} is not a pixel coordinate", c.name, first + i,
                                          axis, wide[i]));
        out[i] = static_cast<uint16_t>(wide[i]);
      }
    }
    if (limit == 0) return;
    for (uint64_t i = 0; i < count; ++i)
      if (out[i] >= limit)
        throw_in_file(path, fmt::format("dataset {}: index {}: {} = {} lies outside the {}x{} sensor", c.name,
                                        first + i, axis, out[i], sensor->width, sensor->height));
  }
};

TumVieEventFile::TumVieEventFile(const std::filesystem::path& file, std::optional<SensorSize> sensor)
    : impl_(std::make_unique<Impl>()) {
  h5::init();
  Impl& m = *impl_;
  m.path = file;
  m.sensor = sensor;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw_in_file(file, "no such file");
  m.file = h5::checked(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), file, "cannot open as an HDF5 file");
  m.x = open_column(m.file.get(), file, "/events/x");
  m.y = open_column(m.file.get(), file, "/events/y");
  m.t = open_column(m.file.get(), file, "/events/t");
  m.p = open_column(m.file.get(), file, "/events/p");
  for (const Column* c : {&m.x, &m.y, &m.p})
    if (c->length != m.t.length)
      throw_in_file(file, fmt::format("datasets disagree in length: {} holds {} values, /events/t holds {}", c->name,
                                      c->length, m.t.length));
  H5EventsInfo& info = m.info;
  info.count = m.t.length;
  if (info.count > kMaxEvents)
    throw_in_file(file, fmt::format("dataset /events/t claims {} events, more than this reader handles", info.count));
  info.x_type = h5::type_name(m.x.type.get());
  info.y_type = h5::type_name(m.y.type.get());
  info.t_type = h5::type_name(m.t.type.get());
  info.p_type = h5::type_name(m.p.type.get());
  for (const Column* c : {&m.x, &m.y, &m.p}) h5::check_filters(c->dataset.get(), file, c->name);
  info.compression = h5::check_filters(m.t.dataset.get(), file, m.t.name);
  m.p_memory_type = H5Tget_class(m.p.type.get()) == H5T_ENUM
                        ? h5::checked(H5Tget_native_type(m.p.type.get(), H5T_DIR_ASCEND), file, "dataset /events/p: type")
                        : h5::checked(H5Tcopy(H5T_NATIVE_INT8), file, "cannot copy a type");

  if (link_exists(m.file.get(), "/t_offset")) {
    const Column offset = open_column(m.file.get(), file, "/t_offset", true);
    // DSEC stores it as a scalar, which has no hyperslabs: read the one value whole.
    h5::check(H5Dread(offset.dataset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &info.t_offset_us), file,
              "cannot read dataset /t_offset");
  }
  if (link_exists(m.file.get(), "/ms_to_idx")) {
    const Column ms = open_column(m.file.get(), file, "/ms_to_idx");
    if (ms.length > (uint64_t{1} << 32))
      throw_in_file(file, fmt::format("dataset /ms_to_idx claims {} entries (over 49 days)", ms.length));
    h5::check_filters(ms.dataset.get(), file, ms.name);
    m.ms_to_idx.resize(ms.length);
    m.read(ms, H5T_NATIVE_UINT64, 0, ms.length, m.ms_to_idx.data());
    for (uint64_t i = 0; i < ms.length; ++i) {
      if (m.ms_to_idx[i] > info.count)
        throw_in_file(file, fmt::format("dataset /ms_to_idx: entry {} = {} exceeds the event count {}", i,
                                        m.ms_to_idx[i], info.count));
      if (i > 0 && m.ms_to_idx[i] < m.ms_to_idx[i - 1])
        throw_in_file(file, fmt::format("dataset /ms_to_idx: entry {} = {} is smaller than entry {} = {}", i,
                                        m.ms_to_idx[i], i - 1, m.ms_to_idx[i - 1]));
    }
    info.ms_entries = ms.length;
  }
  if (info.count > 0) {
    info.t_first = m.seconds(m.raw_t(0), 0);
    info.t_last = m.seconds(m.raw_t(info.count - 1), info.count - 1);
  }
}

TumVieEventFile::~TumVieEventFile() = default;
TumVieEventFile::TumVieEventFile(TumVieEventFile&&) noexcept = default;
TumVieEventFile& TumVieEventFile::operator=(TumVieEventFile&&) noexcept = default;

const H5EventsInfo& TumVieEventFile::info() const noexcept { return impl_->info; }
const std::filesystem::path& TumVieEventFile::path() const noexcept { return impl_->path; }

EventStream TumVieEventFile::read_all() const { return read_indices(0, impl_->info.count); }

EventStream TumVieEventFile::read_indices(uint64_t first, uint64_t last) const {
  const Impl& m = *impl_;
  if (first > last || last > m.info.count)
    throw_in_file(m.path, fmt::format("event range [{}, {}) is outside the file's {} events", first, last, m.info.count));
  const uint64_t n = last - first;
  EventStream s;
  if (m.sensor) s.sensor = *m.sensor;
  try {
    s.t.resize(n);
    s.x.resize(n);
    s.y.resize(n);
    s.p.resize(n);
  } catch (const std::bad_alloc&) {
    throw_in_file(m.path, fmt::format("not enough memory for {} events", n));
  }
  std::vector<int64_t> raw, wide;
  std::vector<int8_t> polarity;
  int64_t previous = std::numeric_limits<int64_t>::min();
  for (uint64_t done = 0; done < n; done += kBlock) {
    const uint64_t count = std::min(kBlock, n - done), index = first + done;
    m.read_coordinates(m.x, index, count, s.x.data() + done, m.sensor ? m.sensor->width : 0, 'x', wide);
    m.read_coordinates(m.y, index, count, s.y.data() + done, m.sensor ? m.sensor->height : 0, 'y', wide);

    raw.resize(count);
    m.read(m.t, H5T_NATIVE_INT64, index, count, raw.data());
    for (uint64_t i = 0; i < count; ++i) {
      if (raw[i] < previous)
        throw_in_file(m.path, fmt::format("dataset /events/t: index {}: t = {} µs is earlier than the previous event's "
                                          "{} µs (events must be in time order)",
                                          index + i, raw[i], previous));
      previous = raw[i];
      s.t[done + i] = m.seconds(raw[i], index + i);
    }

    polarity.resize(count);
    m.read(m.p, m.p_memory_type.get(), index, count, polarity.data());
    for (uint64_t i = 0; i < count; ++i) {
      // Wider stored types are clipped into int8 on read, which never turns an invalid value into 0 or 1.
      if (polarity[i] != 0 && polarity[i] != 1)
        throw_in_file(m.path, fmt::format("dataset /events/p: index {}: polarity {} is not 0 or 1", index + i,
                                          polarity[i]));
      s.p[done + i] = polarity[i] ? int8_t{1} : int8_t{-1};
    }
  }
  return s;
}

std::pair<uint64_t, uint64_t> TumVieEventFile::index_range(double t0, double t1) const {
  const Impl& m = *impl_;
  if (std::isnan(t0) || std::isnan(t1)) throw_in_file(m.path, "time slice bounds must be numbers");
  const uint64_t n = m.info.count;
  const uint64_t entries = m.ms_to_idx.size();
  if (n == 0) return {0, 0};
  if (entries == 0) {
    // No index: binary search over single timestamps (each read decompresses one chunk).
    auto lower_bound = [&](double target) {
      uint64_t lo = 0, hi = n;
      while (lo < hi) {
        const uint64_t mid = lo + (hi - lo) / 2;
        if (m.seconds(m.raw_t(mid), mid) < target) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    };
    const uint64_t first = lower_bound(t0);
    return {first, t1 <= t0 ? first : std::max(first, lower_bound(t1))};
  }

  // Milliseconds of stored t around the bounds, one either side to absorb rounding.
  auto to_ms = [&](double t, double margin) {
    const double ms = std::floor((t * 1e6 - static_cast<double>(m.info.t_offset_us)) / 1000.0) + margin;
    return static_cast<int64_t>(std::clamp(ms, -1.0, static_cast<double>(entries)));
  };
  // Entry k claims that event ms_to_idx[k] is the first with t >= k ms; checked where it is used.
  auto entry = [&](int64_t k) {
    const uint64_t index = m.ms_to_idx[static_cast<size_t>(k)];
    const int64_t bound = k * 1000;
    const bool before_ok = index == 0 || m.raw_t(index - 1) < bound;
    const bool at_ok = index == n || m.raw_t(index) >= bound;
    if (!before_ok || !at_ok)
      throw_in_file(m.path, fmt::format("dataset /ms_to_idx: entry {} = {} does not match /events/t (the first event at "
                                        "or after {} µs is elsewhere)",
                                        k, index, bound));
    return index;
  };
  const int64_t ms_lo = to_ms(t0, -1), ms_hi = to_ms(std::max(t0, t1), 1);
  const uint64_t coarse_first = ms_lo < 0 ? 0 : entry(std::min<int64_t>(ms_lo, static_cast<int64_t>(entries) - 1));
  const uint64_t coarse_last = ms_hi >= static_cast<int64_t>(entries) ? n : entry(std::max<int64_t>(ms_hi, 0));
  if (coarse_last <= coarse_first) return {coarse_first, coarse_first};

  std::vector<double> times(coarse_last - coarse_first);
  std::vector<int64_t> raw(times.size());
  m.read(m.t, H5T_NATIVE_INT64, coarse_first, raw.size(), raw.data());
  for (size_t i = 0; i < raw.size(); ++i) {
    if (i > 0 && raw[i] < raw[i - 1])
      throw_in_file(m.path, fmt::format("dataset /events/t: index {}: t = {} µs is earlier than the previous event's "
                                        "{} µs (events must be in time order)",
                                        coarse_first + i, raw[i], raw[i - 1]));
    times[i] = m.seconds(raw[i], coarse_first + i);
  }
  const auto first = std::lower_bound(times.begin(), times.end(), t0);
  const auto last = t1 <= t0 ? first : std::lower_bound(first, times.end(), t1);
  return {coarse_first + static_cast<uint64_t>(first - times.begin()),
          coarse_first + static_cast<uint64_t>(last - times.begin())};
}

EventStream TumVieEventFile::read_slice(double t0, double t1) const {
  const auto [first, last] = index_range(t0, t1);
  return read_indices(first, last);
}

}  // namespace e2egs::host
