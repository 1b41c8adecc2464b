#include "host/events/dataset.hpp"
#include "host/events/ecd_reader.hpp"
#include "host/events/tumvie_h5.hpp"
#include "host/io/input_error.hpp"
#include "tests/events/event_fixtures.hpp"
#include "tests/temp_dir.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace e2egs::testing {
namespace {

using host::EventFormat;

std::string ecd_text(const host::EventStream& s) {
  std::string text = "# t x y p\n";
  for (size_t i = 0; i < s.size(); ++i) text += fmt::format("{:.6f} {} {} {}\n", s.t[i], s.x[i], s.y[i], s.p[i] > 0 ? 1 : 0);
  return text;
}

TEST(EventDataset, DetectsFormatsFromFilesAndFolders) {
  TempDir dir;
  const auto events = random_events(10, 21);
  dir.write("ecd/events.txt", ecd_text(events));
  for (const char* folder : {"tum", "replica"}) std::filesystem::create_directories(dir / folder);
  host::write_tumvie_events(dir / "tum/seq-events_left.h5", events);
  dir.write("tum/seq-imu.h5", "");  // not an event file: ignored
  host::write_replica_events(dir / "replica/gray_events_data.npy", events);
  EXPECT_EQ(host::detect_event_format(dir / "ecd"), EventFormat::Ecd);
  EXPECT_EQ(host::detect_event_format(dir / "ecd/events.txt"), EventFormat::Ecd);
  EXPECT_EQ(host::detect_event_format(dir / "tum"), EventFormat::TumVie);
  EXPECT_EQ(host::detect_event_format(dir / "tum/seq-events_left.h5"), EventFormat::TumVie);
  EXPECT_EQ(host::detect_event_format(dir.write("x.HDF5", "")), EventFormat::TumVie);
  EXPECT_EQ(host::detect_event_format(dir / "replica"), EventFormat::ReplicaNpy);
  EXPECT_EQ(host::detect_event_format(dir / "replica/gray_events_data.npy"), EventFormat::ReplicaNpy);
  EXPECT_EQ(host::event_file(dir / "tum", EventFormat::TumVie), dir / "tum/seq-events_left.h5");

  host::write_tumvie_events(dir / "tum/seq-events_right.h5", events);
  expect_input_error([&] { host::detect_event_format(dir / "tum"); },
                     {"several event files", "seq-events_left.h5, seq-events_right.h5"});
  std::filesystem::create_directories(dir / "empty");
  expect_input_error([&] { host::detect_event_format(dir / "empty"); },
                     {"empty", "events.txt", "*events*.h5", "gray_events_data.npy"});
  expect_input_error([&] { host::detect_event_format(dir.write("e.csv", "")); }, {"e.csv", "'.csv'", ".npy"});
  expect_input_error([&] { host::detect_event_format(dir / "nope"); }, {"nope", "no such file"});
}

TEST(EventDataset, ParsesFormatNames) {
  EXPECT_EQ(host::parse_event_format("ecd"), EventFormat::Ecd);
  EXPECT_EQ(host::parse_event_format("tum-vie"), EventFormat::TumVie);
  EXPECT_EQ(host::parse_event_format("replica"), EventFormat::ReplicaNpy);
  for (auto f : {EventFormat::Ecd, EventFormat::TumVie, EventFormat::ReplicaNpy})
    EXPECT_EQ(host::parse_event_format(host::event_format_name(f)), f);
  expect_input_error([] { host::parse_event_format("aedat"); }, {"'aedat'", "ecd, tum-vie or replica"});
}

TEST(EventDataset, EveryFormatReadsTheSameEventsAndWindows) {
  TempDir dir;
  const auto events = random_events(5000, 22);
  dir.write("ecd/events.txt", ecd_text(events));
  for (const char* folder : {"tum", "replica"}) std::filesystem::create_directories(dir / folder);
  host::write_tumvie_events(dir / "tum/events.h5", events);
  host::write_replica_events(dir / "replica/gray_events_data.npy", events);
  const host::SensorSize sensor{240, 180};
  const host::TimeWindow window{events.t[1000], events.t[4000]};
  const auto [first, last] = events.index_range(window.t0, window.t1);
  ASSERT_GT(last, first);
  for (const char* folder : {"ecd", "tum", "replica"}) {
    SCOPED_TRACE(folder);
    const EventFormat format = host::detect_event_format(dir / folder);
    expect_same_events(host::read_events(dir / folder, format, sensor), events);
    expect_same_events(host::read_events(dir / folder, format, sensor, window), sub_stream(events, first, last));
  }
}

}  // namespace
}  // namespace e2egs::testing
