#include "host/events/tumvie_h5.hpp"
#include "host/io/input_error.hpp"
#include "tests/events/event_fixtures.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>
#include <memory>

namespace e2egs::testing {
namespace {

using host::SensorSize;

// A dataset written with HDF5's raw API, for layouts the project's writer never produces.
struct RawDataset {
  std::string name;
  hid_t file_type;
  std::vector<int64_t> values;
};

void write_raw(const std::filesystem::path& path, const std::vector<RawDataset>& datasets) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t links = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(links, 1);
  for (const auto& d : datasets) {
    const hsize_t n = d.values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t set = H5Dcreate2(file, d.name.c_str(), d.file_type, space, links, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(set, 0) << d.name;
    ASSERT_GE(H5Dwrite(set, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()), 0);
    H5Dclose(set);
    H5Sclose(space);
  }
  H5Pclose(links);
  H5Fclose(file);
}

std::vector<RawDataset> raw_events(std::vector<int64_t> x, std::vector<int64_t> y, std::vector<int64_t> t,
                                   std::vector<int64_t> p) {
  return {{"/events/x", H5T_STD_U16LE, std::move(x)},
          {"/events/y", H5T_STD_U16LE, std::move(y)},
          {"/events/t", H5T_STD_I64LE, std::move(t)},
          {"/events/p", H5T_STD_U8LE, std::move(p)},
          {"/ms_to_idx", H5T_STD_U64LE, {0}}};
}

void delete_link(const std::filesystem::path& path, const char* name) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  ASSERT_GE(H5Ldelete(file, name, H5P_DEFAULT), 0);
  H5Fclose(file);
}

TEST(TumVieH5, BloscRoundTripIsExactAndCompressed) {
  TempDir dir;
  const auto events = random_events(50000, 1);
  const auto file = dir / "seq-events_left.h5";
  host::write_tumvie_events(file, events, {.chunk_events = 4096});

  // The pipeline as HDF5 itself reports it, independent of the reader under test.
  const hid_t h = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(h, 0);
  for (const char* name : {"/events/x", "/events/y", "/events/t", "/events/p"}) {
    const hid_t set = H5Dopen2(h, name, H5P_DEFAULT);
    const hid_t plist = H5Dget_create_plist(set);
    ASSERT_EQ(H5Pget_nfilters(plist), 1) << name;
    unsigned flags = 0, config = 0;
    size_t values = 0;
    EXPECT_EQ(H5Pget_filter2(plist, 0, &flags, &values, nullptr, 0, nullptr, &config), 32001) << name;
    const hid_t type = H5Dget_type(set);
    EXPECT_LT(H5Dget_storage_size(set), events.size() * H5Tget_size(type)) << name << " is not smaller stored";
    H5Tclose(type);
    H5Pclose(plist);
    H5Dclose(set);
  }
  H5Fclose(h);

  const host::TumVieEventFile reader(file, SensorSize{240, 180});
  EXPECT_EQ(reader.info().count, events.size());
  EXPECT_EQ(reader.info().compression, "blosc");
  EXPECT_EQ(reader.info().x_type, "uint16");
  EXPECT_EQ(reader.info().t_type, "int64");
  EXPECT_EQ(reader.info().p_type, "uint8");
  EXPECT_EQ(reader.info().t_first, events.t.front());
  EXPECT_EQ(reader.info().t_last, events.t.back());
  EXPECT_EQ(reader.info().ms_entries, static_cast<uint64_t>(std::llround(events.t.back() * 1e6) / 1000 + 1));
  expect_same_events(reader.read_all(), events);
}

TEST(TumVieH5, UncompressedAndEmptyFiles) {
  TempDir dir;
  const auto events = random_events(3000, 2);
  host::write_tumvie_events(dir / "plain.h5", events, {.compress = false});
  const host::TumVieEventFile plain(dir / "plain.h5", SensorSize{240, 180});
  EXPECT_EQ(plain.info().compression, "none");
  expect_same_events(plain.read_all(), events);

  host::EventStream empty;
  empty.sensor = {240, 180};
  host::write_tumvie_events(dir / "empty.h5", empty);
  const host::TumVieEventFile none(dir / "empty.h5", SensorSize{240, 180});
  EXPECT_EQ(none.info().count, 0u);
  EXPECT_TRUE(none.read_all().empty());
  EXPECT_TRUE(none.read_slice(0, 1).empty());
}

TEST(TumVieH5, SlicesThroughMsToIdxEqualTheBruteForceFilter) {
  TempDir dir;
  const auto events = random_events(40000, 3, {240, 180}, 1500);
  host::write_tumvie_events(dir / "e.h5", events, {.chunk_events = 1000});
  auto reader = std::make_unique<host::TumVieEventFile>(dir / "e.h5", SensorSize{240, 180});
  std::mt19937 rng(4);
  const double span = events.t.back() + 0.01;
  std::vector<std::pair<double, double>> windows = {
      {-1, 0}, {-1, 1e9}, {0, span}, {events.t[100], events.t[100]}, {events.t[500], events.t[499]},
      {events.t[7], events.t[9000]}, {span, span + 1}, {0.0015, 0.0016}};
  for (int i = 0; i < 200; ++i) {
    std::uniform_real_distribution<double> u(-0.01, span);
    const double a = u(rng), b = rng() % 4 == 0 ? a + 0.0005 : u(rng);
    windows.emplace_back(std::min(a, b), std::max(a, b));
  }
  for (const auto& [t0, t1] : windows) {
    const auto expected = events.index_range(t0, t1);
    const auto got = reader->index_range(t0, t1);
    ASSERT_EQ(got.first, expected.first) << "[" << t0 << ", " << t1 << ")";
    ASSERT_EQ(got.second, expected.second) << "[" << t0 << ", " << t1 << ")";
  }
  const auto [first, last] = events.index_range(events.t[1234], events.t[5678]);
  expect_same_events(reader->read_slice(events.t[1234], events.t[5678]), sub_stream(events, first, last));
  reader.reset();  // HDF5 refuses to reopen a file for writing while it is open for reading

  // Without /ms_to_idx, slicing falls back to a binary search and agrees.
  delete_link(dir / "e.h5", "/ms_to_idx");
  const host::TumVieEventFile bare(dir / "e.h5");
  EXPECT_EQ(bare.info().ms_entries, 0u);
  for (const auto& [t0, t1] : windows) ASSERT_EQ(bare.index_range(t0, t1), events.index_range(t0, t1));
}

TEST(TumVieH5, TimeOffsetIsAddedToEveryTimestamp) {
  TempDir dir;
  const int64_t offset = 1'600'000'000'000'000;  // a DSEC-like epoch offset in µs
  const auto events = random_events(5000, 5, {640, 480}, offset + 250);
  host::write_tumvie_events(dir / "dsec.h5", events, {.t_offset_us = offset});
  const host::TumVieEventFile reader(dir / "dsec.h5", SensorSize{640, 480});
  EXPECT_EQ(reader.info().t_offset_us, offset);
  EXPECT_LT(reader.info().ms_entries, 1'000'000u);  // ms_to_idx counts from the offset, not from 1970
  expect_same_events(reader.read_all(), events);
  const double t0 = events.t[1000], t1 = events.t[4000];
  const auto [first, last] = events.index_range(t0, t1);
  expect_same_events(reader.read_slice(t0, t1), sub_stream(events, first, last));
}

TEST(TumVieH5, AcceptsOtherIntegerDtypes) {
  TempDir dir;
  auto datasets = raw_events({1, 2, 3}, {4, 5, 6}, {10, 20, 30}, {0, 1, 1});
  datasets[0].file_type = H5T_STD_I32LE;
  datasets[1].file_type = H5T_STD_U32BE;
  datasets[3].file_type = H5T_STD_I16LE;
  write_raw(dir / "types.h5", datasets);
  const host::TumVieEventFile reader(dir / "types.h5");
  EXPECT_EQ(reader.info().x_type, "int32");
  EXPECT_EQ(reader.info().p_type, "int16");
  const auto s = reader.read_all();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s.x[2], 3);
  EXPECT_EQ(s.y[0], 4);
  EXPECT_EQ(s.t[1], 20e-6);
  EXPECT_EQ(s.p[0], -1);
  EXPECT_EQ(s.p[1], 1);
}

TEST(TumVieH5, ErrorsNameFileAndDataset) {
  TempDir dir;
  const auto make = [&](const std::string& name, std::vector<RawDataset> d) {
    write_raw(dir / name, d);
    return dir / name;
  };
  const auto read = [](const std::filesystem::path& f, std::optional<SensorSize> sensor = {}) {
    return [f, sensor] { host::TumVieEventFile(f, sensor).read_all(); };
  };
  expect_input_error(read(make("order.h5", raw_events({1, 2, 3}, {1, 1, 1}, {10, 30, 20}, {0, 1, 0}))),
                     {"order.h5", "/events/t", "index 2", "earlier"});
  expect_input_error(read(make("pol.h5", raw_events({1, 2, 3}, {1, 1, 1}, {10, 20, 30}, {0, 2, 0}))),
                     {"pol.h5", "/events/p", "index 1", "polarity 2"});
  expect_input_error(read(make("outside.h5", raw_events({1, 240, 3}, {1, 1, 1}, {1, 2, 3}, {0, 1, 0})), SensorSize{240, 180}),
                     {"outside.h5", "/events/x", "index 1", "outside the 240x180 sensor"});
  auto negative = raw_events({1, -1, 3}, {1, 1, 1}, {1, 2, 3}, {0, 1, 0});
  negative[0].file_type = H5T_STD_I16LE;
  expect_input_error(read(make("negative.h5", negative)), {"negative.h5", "/events/x", "index 1", "-1"});
  expect_input_error(read(make("length.h5", raw_events({1, 2}, {1, 1, 1}, {1, 2, 3}, {0, 1, 0}))),
                     {"length.h5", "disagree", "/events/x holds 2", "/events/t holds 3"});
  auto floats = raw_events({1, 2, 3}, {1, 1, 1}, {1, 2, 3}, {0, 1, 0});
  floats[1].file_type = H5T_IEEE_F32LE;
  expect_input_error(read(make("float.h5", floats)), {"float.h5", "/events/y", "float32", "expected integers"});
  auto ms = raw_events({1, 2, 3}, {1, 1, 1}, {100, 2000, 3000}, {0, 1, 0});
  ms[4].values = {0, 1, 2, 2};  // entry 2 should be 1: t[1] = 2000 µs is the first at or after 2 ms
  expect_input_error([&] { host::TumVieEventFile(make("ms.h5", ms)).read_slice(0.0031, 0.0035); },
                     {"ms.h5", "/ms_to_idx", "entry 2 = 2", "does not match"});
  ms[4].values = {0, 2, 1};
  expect_input_error(read(make("ms_order.h5", ms)), {"ms_order.h5", "/ms_to_idx", "entry 2 = 1 is smaller"});

  host::write_tumvie_events(dir / "missing.h5", random_events(100, 6));
  delete_link(dir / "missing.h5", "/events/p");
  expect_input_error(read(dir / "missing.h5"), {"missing.h5", "missing dataset /events/p"});
  write_raw(dir / "nogroup.h5", {{"/x", H5T_STD_U16LE, {1}}});
  expect_input_error(read(dir / "nogroup.h5"), {"nogroup.h5", "missing dataset /events/x"});

  host::write_tumvie_events(dir / "whole.h5", random_events(20000, 7));
  std::string bytes;
  {
    std::ifstream in(dir / "whole.h5", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  dir.write("truncated.h5", bytes.substr(0, bytes.size() / 2));
  expect_input_error(read(dir / "truncated.h5"), {"truncated.h5", "cannot open as an HDF5 file", "truncated"});
  dir.write("text.h5", "0.1 1 2 1\n");
  expect_input_error(read(dir / "text.h5"), {"text.h5", "cannot open as an HDF5 file"});
  expect_input_error(read(dir / "absent.h5"), {"absent.h5", "no such file"});
}

TEST(TumVieH5, MissingBloscFilterIsNamed) {
  TempDir dir;
  host::write_tumvie_events(dir / "blosc.h5", random_events(100, 8));
  // In a child process, so that unregistering the filter cannot affect other tests.
  EXPECT_EXIT(
      {
        H5PLset_loading_state(0);
        H5Zunregister(32001);
        try {
          host::TumVieEventFile reader(dir / "blosc.h5");
        } catch (const host::InputError& e) {
          std::fprintf(stderr, "%s\n", e.what());
          std::_Exit(0);
        }
        std::_Exit(1);
      },
      ::testing::ExitedWithCode(0), "blosc.h5: dataset /events/x is compressed with the Blosc filter .HDF5 filter 32001.");
}

TEST(TumVieH5, CorruptBloscChunkHeaderIsReportedNotDecoded) {
  TempDir dir;
  const auto file = dir / "corrupt.h5";
  host::write_tumvie_events(file, random_events(20000, 10), {.chunk_events = 4096});
  haddr_t address = HADDR_UNDEF;
  {
    const hid_t h = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t set = H5Dopen2(h, "/events/t", H5P_DEFAULT);
    const hsize_t offset = 8192;
    unsigned mask = 0;
    hsize_t size = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(set, &offset, &mask, &address, &size), 0);
    ASSERT_EQ(mask, 0u) << "the chunk is compressed";
    H5Dclose(set);
    H5Fclose(h);
  }
  // Blosc's header holds the compressed size at bytes 12-15; claim far more than is stored.
  std::fstream out(file, std::ios::binary | std::ios::in | std::ios::out);
  out.seekp(static_cast<std::streamoff>(address + 14));
  out.put('\x7f');
  out.close();
  const host::TumVieEventFile reader(file);
  EXPECT_EQ(reader.read_indices(0, 8192).size(), 8192u);  // chunks before it are fine
  expect_input_error([&] { reader.read_all(); }, {"corrupt.h5", "/events/t", "Blosc chunk at element 8192 is corrupt"});
}

TEST(TumVieH5, WriterRejectsInconsistentStreams) {
  TempDir dir;
  auto events = random_events(10, 9);
  events.t[5] = events.t[4] - 1;
  expect_input_error([&] { host::write_tumvie_events(dir / "w.h5", events); }, {"w.h5", "event 5", "time order"});
  EXPECT_FALSE(std::filesystem::exists(dir / "w.h5"));
}

}  // namespace
}  // namespace e2egs::testing
