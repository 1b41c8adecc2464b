#include "host/events/npy_format.hpp"
#include "host/events/replica_npy.hpp"
#include "host/io/input_error.hpp"
#include "tests/events/event_fixtures.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

namespace e2egs::testing {
namespace {

using host::ReplicaColumns;
using host::SensorSize;

// An npy file from a literal header dict and float64 rows, to write what the writer never would.
std::string npy_bytes(const std::string& dict, const std::vector<double>& values, int major = 1) {
  std::string text = dict + "\n";
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const size_t n = text.size();
  out += static_cast<char>(n & 0xFF);
  out += static_cast<char>((n >> 8) & 0xFF);
  if (major > 1) out += std::string("\0\0", 2);
  out += text;
  out.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double));
  return out;
}

std::string f8_dict(size_t rows) {
  return "{'descr': '<f8', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", 4), }";
}

host::EventStream read(const std::filesystem::path& f, host::ReplicaReadOptions o = {}) {
  return host::read_replica_events(f, o);
}

TEST(ReplicaNpy, RoundTripFloat64AndFloat32) {
  TempDir dir;
  const auto events = random_events(20000, 11);
  host::write_replica_events(dir / "gray_events_data.npy", events);
  const auto back = read(dir / "gray_events_data.npy", {.sensor = SensorSize{240, 180}});
  expect_same_events(back, events);

  // float32 holds times of k/1024 s exactly.
  host::EventStream coarse;
  coarse.sensor = {346, 260};
  for (int i = 0; i < 5000; ++i) coarse.push_back(i / 1024.0, static_cast<uint16_t>(i % 346), static_cast<uint16_t>(i % 260), i % 3 ? 1 : -1);
  host::write_replica_events(dir / "f4.npy", coarse, {.dtype = host::NpyDtype::Float32});
  std::ifstream in(dir / "f4.npy", std::ios::binary);
  std::string bytes(std::istreambuf_iterator<char>(in), {});
  EXPECT_NE(bytes.find("'descr': '<f4'"), std::string::npos);
  EXPECT_EQ(bytes.find('\n') + 1, 128u) << "the data starts on a 64-byte boundary";
  EXPECT_EQ(bytes.size(), 128u + 5000u * 16u);
  expect_same_events(read(dir / "f4.npy", {.sensor = SensorSize{346, 260}}), coarse);
}

TEST(ReplicaNpy, ColumnOrderAndZeroOnePolarity) {
  TempDir dir;
  const auto events = random_events(3000, 12);
  const ReplicaColumns txyp = host::parse_replica_columns("txyp");
  EXPECT_EQ(txyp, (ReplicaColumns{1, 2, 0, 3}));
  EXPECT_EQ(host::to_string(txyp), "txyp");
  host::write_replica_events(dir / "a.npy", events, {.columns = txyp, .zero_one_polarity = true});
  expect_same_events(read(dir / "a.npy", {.columns = txyp, .sensor = SensorSize{240, 180}}), events);
  // Read with the default order instead, the values contradict it somewhere and are reported.
  expect_input_error([&] { read(dir / "a.npy"); }, {"a.npy", "row ", "column order 'xytp'"});
  EXPECT_THROW(host::parse_replica_columns("xxtp"), host::InputError);
  EXPECT_THROW(host::parse_replica_columns("xyt"), host::InputError);
}

TEST(ReplicaNpy, TimeWindowAndScale) {
  TempDir dir;
  const auto events = random_events(4000, 13);
  host::write_replica_events(dir / "e.npy", events);
  const double t0 = events.t[500], t1 = events.t[3500];
  const auto [first, last] = events.index_range(t0, t1);
  auto window = read(dir / "e.npy", {.sensor = SensorSize{240, 180}, .window = host::TimeWindow{t0, t1}});
  expect_same_events(window, sub_stream(events, first, last));
  const auto scaled = read(dir / "e.npy", {.seconds_per_unit = 1e-3});
  EXPECT_DOUBLE_EQ(scaled.t[100], events.t[100] * 1e-3);
}

TEST(ReplicaNpy, AcceptsHeaderVariants) {
  TempDir dir;
  const std::vector<double> rows = {1, 2, 0.5, 1, 3, 4, 0.5, -1};
  for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{
           {"v2.npy", npy_bytes(f8_dict(2), rows, 2)},
           {"v3.npy", npy_bytes(f8_dict(2), rows, 3)},
           {"quotes.npy", npy_bytes("{\"shape\":(2,4),\"fortran_order\":False,\"descr\":\"<f8\"}", rows)}}) {
    const auto s = read(dir.write(name, bytes));
    ASSERT_EQ(s.size(), 2u) << name;
    EXPECT_EQ(s.x[1], 3);
    EXPECT_EQ(s.p[1], -1);
  }
  EXPECT_EQ(host::make_npy_header("<f8", {7}).find("(7,)") != std::string::npos, true);
}

TEST(ReplicaNpy, ErrorsNameFileAndFieldOrRow) {
  TempDir dir;
  const std::vector<double> good = {1, 2, 0.5, 1, 3, 4, 0.6, -1};
  auto expect = [&](const std::string& name, const std::string& bytes, std::initializer_list<std::string> parts,
                    std::optional<SensorSize> sensor = {}) {
    const auto f = dir.write(name, bytes);
    expect_input_error([&] { read(f, {.sensor = sensor}); }, parts);
  };
  expect("magic.npy", "not numpy at all", {"magic.npy", "not an npy file"});
  expect("version.npy", npy_bytes(f8_dict(2), good, 4), {"version.npy", "version 4.0"});
  expect("dtype.npy", npy_bytes("{'descr': '<i4', 'fortran_order': False, 'shape': (2, 4)}", good),
         {"dtype.npy", "dtype '<i4'", "'<f4'"});
  expect("endian.npy", npy_bytes("{'descr': '>f8', 'fortran_order': False, 'shape': (2, 4)}", good), {"dtype '>f8'"});
  expect("fortran.npy", npy_bytes("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 4)}", good),
         {"fortran.npy", "fortran_order is True"});
  expect("shape.npy", npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3)}", good),
         {"shape.npy", "shape (2, 3) is not (N, 4)"});
  expect("flat.npy", npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (8,)}", good), {"shape (8)"});
  expect("key.npy", npy_bytes("{'descr': '<f8', 'shape': (2, 4)}", good), {"key.npy", "missing key 'fortran_order'"});
  expect("syntax.npy", npy_bytes("{'descr': '<f8' 'fortran_order': False}", good), {"syntax.npy", "npy header"});
  expect("header.npy", npy_bytes(f8_dict(2), good).substr(0, 40), {"header.npy", "truncated"});
  expect("data.npy", npy_bytes(f8_dict(3), good), {"data.npy", "truncated", "declares 3 rows", "holds 2"});
  const auto whole = npy_bytes(f8_dict(2), good);
  expect("cut.npy", whole.substr(0, whole.size() - 3), {"cut.npy", "truncated", "holds 1"});
  expect("extra.npy", npy_bytes(f8_dict(1), good), {"extra.npy", "32 bytes follow the 1 rows"});
  expect("frac.npy", npy_bytes(f8_dict(2), {1, 2, 0.5, 1, 3.5, 4, 0.6, -1}), {"frac.npy", "row 1", "x = 3.5"});
  expect("neg.npy", npy_bytes(f8_dict(2), {1, -2, 0.5, 1, 3, 4, 0.6, -1}), {"row 0", "y = -2"});
  expect("time.npy", npy_bytes(f8_dict(2), {1, 2, 0.5, 1, 3, 4, 0.4, -1}), {"time.npy", "row 1", "earlier"});
  expect("nan.npy", npy_bytes(f8_dict(2), {1, 2, NAN, 1, 3, 4, 0.4, -1}), {"row 0", "not a finite number"});
  expect("pol.npy", npy_bytes(f8_dict(2), {1, 2, 0.5, 2, 3, 4, 0.6, -1}), {"pol.npy", "row 0", "polarity 2"});
  expect("mixed.npy", npy_bytes(f8_dict(2), {1, 2, 0.5, 0, 3, 4, 0.6, -1}), {"row 1", "mix the 0/1 and -1/+1"});
  expect("sensor.npy", npy_bytes(f8_dict(2), good), {"sensor.npy", "row 1", "outside the 3x5 sensor"}, SensorSize{3, 5});
  expect_input_error([&] { read(dir / "absent.npy"); }, {"absent.npy"});
}

}  // namespace
}  // namespace e2egs::testing
