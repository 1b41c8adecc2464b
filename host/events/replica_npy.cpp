#include "host/events/replica_npy.hpp"

#include "host/events/npy_format.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/io/mapped_file.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <new>
#include <vector>

namespace e2egs::host {

static_assert(std::endian::native == std::endian::little, "npy '<f4'/'<f8' data is read in place");

ReplicaColumns parse_replica_columns(std::string_view order) {
  ReplicaColumns c;
  bool seen[4] = {};
  if (order.size() != 4) throw InputError(fmt::format("column order '{}' is not a permutation of 'xytp'", order));
  for (uint8_t i = 0; i < 4; ++i) {
    const size_t field = std::string_view("xytp").find(order[i]);
    if (field == std::string_view::npos || seen[field])
      throw InputError(fmt::format("column order '{}' is not a permutation of 'xytp'", order));
    seen[field] = true;
    (field == 0 ? c.x : field == 1 ? c.y : field == 2 ? c.t : c.p) = i;
  }
  return c;
}

std::string to_string(ReplicaColumns c) {
  std::string order(4, '?');
  order[c.x % 4] = 'x';
  order[c.y % 4] = 'y';
  order[c.t % 4] = 't';
  order[c.p % 4] = 'p';
  return order;
}

namespace {

void check_columns(const std::filesystem::path& npy, ReplicaColumns c) {
  const unsigned mask = (1u << (c.x & 7)) | (1u << (c.y & 7)) | (1u << (c.t & 7)) | (1u << (c.p & 7));
  if (mask != 0xF || c.x > 3 || c.y > 3 || c.t > 3 || c.p > 3)
    throw_in_file(npy, fmt::format("column order x={} y={} t={} p={} is not a permutation of columns 0-3", c.x, c.y,
                                   c.t, c.p));
}

template <typename Float>
void read_rows(const MappedFile& file, size_t offset, uint64_t rows, const ReplicaReadOptions& o, EventStream& s) {
  const char* data = file.text().data() + offset;
  const std::string order = to_string(o.columns);
  auto fail = [&](uint64_t row, const std::string& what) {
    throw_in_file(file.path(), fmt::format("row {}: {} (assuming column order '{}')", row, what, order));
  };
  auto coordinate = [&](double v, uint64_t row, char axis, uint32_t limit) {
    if (!(v >= 0 && v <= 65535 && v == std::floor(v)))
      fail(row, fmt::format("{} = {} is not a pixel coordinate", axis, v));
    if (o.sensor && v >= limit)
      fail(row, fmt::format("{} = {} lies outside the {}x{} sensor", axis, v, o.sensor->width, o.sensor->height));
    return static_cast<uint16_t>(v);
  };
  double previous_t = -INFINITY;
  bool seen_zero = false, seen_minus_one = false;
  for (uint64_t row = 0; row < rows; ++row) {
    Float v[4];
    std::memcpy(v, data + row * sizeof v, sizeof v);  // the data offset need not be aligned
    const uint16_t x = coordinate(v[o.columns.x], row, 'x', o.sensor ? o.sensor->width : 0);
    const uint16_t y = coordinate(v[o.columns.y], row, 'y', o.sensor ? o.sensor->height : 0);
    const double t = static_cast<double>(v[o.columns.t]) * o.seconds_per_unit;
    if (!std::isfinite(t)) fail(row, fmt::format("t = {} is not a finite number", v[o.columns.t]));
    if (t < previous_t) fail(row, fmt::format("t = {} s is earlier than the previous row's {} s", t, previous_t));
    previous_t = t;
    const Float p = v[o.columns.p];
    if (p != 1 && p != 0 && p != -1) fail(row, fmt::format("polarity {} is not -1, 0 or 1", p));
    seen_zero |= p == 0;
    seen_minus_one |= p == -1;
    if (seen_zero && seen_minus_one) fail(row, "polarities mix the 0/1 and -1/+1 conventions");
    if (o.window && !(t >= o.window->t0 && t < o.window->t1)) continue;
    s.push_back(t, x, y, p == 1 ? int8_t{1} : int8_t{-1});
  }
}

}  // namespace

EventStream read_replica_events(const std::filesystem::path& npy, const ReplicaReadOptions& options) {
  if (!(options.seconds_per_unit > 0) || !std::isfinite(options.seconds_per_unit))
    throw_in_file(npy, fmt::format("time scale {} s per unit must be positive", options.seconds_per_unit));
  check_columns(npy, options.columns);
  const MappedFile file(npy);
  const NpyHeader header = parse_npy_header(file.text(), npy);
  size_t item = 0;
  if (header.descr == "<f4") item = 4;
  else if (header.descr == "<f8") item = 8;
  else
    throw_in_file(npy, fmt::format("npy header: dtype '{}' is not supported: expected '<f4' (float32) or '<f8' "
                                   "(float64)",
                                   header.descr));
  if (header.fortran_order) throw_in_file(npy, "npy header: fortran_order is True; expected a C-order array");
  if (header.shape.size() != 2 || header.shape[1] != 4) {
    std::string shape;
    for (uint64_t d : header.shape) shape += fmt::format("{}{}", shape.empty() ? "" : ", ", d);
    throw_in_file(npy, fmt::format("npy header: shape ({}) is not (N, 4): one event x, y, t, p per row", shape));
  }
  const uint64_t rows = header.shape[0];
  const uint64_t available = file.text().size() - header.data_offset;
  const uint64_t row_bytes = 4 * item;
  if (rows > available / row_bytes)
    throw_in_file(npy, fmt::format("truncated: the header declares {} rows but the data holds {} ({} bytes)", rows,
                                   available / row_bytes, available));
  if (available != rows * row_bytes)
    throw_in_file(npy, fmt::format("{} bytes follow the {} rows the header declares", available - rows * row_bytes, rows));

  EventStream s;
  if (options.sensor) s.sensor = *options.sensor;
  try {
    if (!options.window) s.reserve(rows);
  } catch (const std::bad_alloc&) {
    throw_in_file(npy, fmt::format("not enough memory for {} events", rows));
  }
  if (item == 4) read_rows<float>(file, header.data_offset, rows, options, s);
  else read_rows<double>(file, header.data_offset, rows, options, s);
  return s;
}

void write_replica_events(const std::filesystem::path& npy, const EventStream& e, const ReplicaWriteOptions& options) {
  if (e.x.size() != e.size() || e.y.size() != e.size() || e.p.size() != e.size())
    throw_in_file(npy, "cannot write: event columns disagree in length");
  check_columns(npy, options.columns);
  const bool f32 = options.dtype == NpyDtype::Float32;
  const std::string header = make_npy_header(f32 ? "<f4" : "<f8", {e.size(), 4});
  write_atomically(npy, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    constexpr size_t kBlockRows = 1u << 16;
    std::vector<char> block;
    for (size_t first = 0; first < e.size(); first += kBlockRows) {
      const size_t rows = std::min(kBlockRows, e.size() - first);
      block.resize(rows * 4 * (f32 ? 4 : 8));
      for (size_t r = 0; r < rows; ++r) {
        const size_t i = first + r;
        double v[4];
        v[options.columns.x] = e.x[i];
        v[options.columns.y] = e.y[i];
        v[options.columns.t] = e.t[i];
        v[options.columns.p] = e.p[i] > 0 ? 1.0 : options.zero_one_polarity ? 0.0 : -1.0;
        for (size_t c = 0; c < 4; ++c) {
          if (f32) {
            const float f = static_cast<float>(v[c]);
            std::memcpy(block.data() + (r * 4 + c) * 4, &f, 4);
          } else {
            std::memcpy(block.data() + (r * 4 + c) * 8, &v[c], 8);
          }
        }
      }
      out.write(block.data(), static_cast<std::streamsize>(block.size()));
    }
    out.close();
    if (!out) throw_in_file(npy, "cannot write the npy file (disk full?)");
  });
}

}  // namespace e2egs::host
