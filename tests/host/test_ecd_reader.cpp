#include "host/events/ecd_reader.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

namespace e2egs::testing {
namespace {

using host::InputError;

// Expects read_ecd_events to throw an InputError whose message holds every one of `parts`.
void expect_error(const std::string& contents, std::initializer_list<std::string> parts,
                  std::optional<host::SensorSize> sensor = host::SensorSize{240, 180}) {
  TempDir dir;
  const auto file = dir.write("events.txt", contents);
  try {
    host::read_ecd_events(file, sensor);
    ADD_FAILURE() << "no error for:\n" << contents;
  } catch (const InputError& e) {
    for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(EcdReader, ReadsEventsWithBothPolarityConventions) {
  TempDir dir;
  const auto file = dir.write("events.txt",
                              "# t x y p\n"
                              "0.000100 10 20 1\n"
                              "0.000200 11 21 0\r\n"
                              "\n"
                              "0.000300\t239 179 -1\n"
                              "0.000300 0 0 +1");  // no trailing newline
  const host::EventStream s = host::read_ecd_events(file, host::SensorSize{240, 180});
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s.t[0], 0.0001);
  EXPECT_EQ(s.x[0], 10);
  EXPECT_EQ(s.y[0], 20);
  EXPECT_EQ(s.p[0], 1);
  EXPECT_EQ(s.p[1], -1);
  EXPECT_EQ(s.x[2], 239);
  EXPECT_EQ(s.p[2], -1);
  EXPECT_EQ(s.p[3], 1);
  EXPECT_EQ(s.sensor, (host::SensorSize{240, 180}));
}

TEST(EcdReader, EmptyFileGivesEmptyStream) {
  TempDir dir;
  EXPECT_TRUE(host::read_ecd_events(dir.write("events.txt", ""), host::SensorSize{4, 4}).empty());
}

TEST(EcdReader, ErrorsNameFileAndLine) {
  expect_error("0.1 1 2 1\n0.2 1 2\n", {"events.txt:2:", "expected 4 fields", "found 3"});
  expect_error("0.1 1 2 1 7\n", {"events.txt:1:", "more than 4"});
  expect_error("0.1 1 2 1\n0.2 1 2 2\n", {"events.txt:2:", "polarity '2'"});
  expect_error("0.1 1 2 1\n0.05 1 2 1\n", {"events.txt:2:", "earlier than the previous"});
  expect_error("abc 1 2 1\n", {"events.txt:1:", "timestamp 'abc'"});
  expect_error("nan 1 2 1\n", {"events.txt:1:", "not a finite number"});
  expect_error("0.1 -1 2 1\n", {"events.txt:1:", "x '-1'"});
  expect_error("0.1 1.5 2 1\n", {"events.txt:1:", "x '1.5'"});
  expect_error("0.1 1 2 1\n0.2 240 2 1\n", {"events.txt:2:", "outside the 240x180 sensor"});
  expect_error("0.1 1 180 1\n", {"events.txt:1:", "outside"});
}

TEST(EcdReader, MissingFileIsAnInputError) {
  TempDir dir;
  EXPECT_THROW(host::read_ecd_events(dir / "nope.txt"), InputError);
  EXPECT_THROW(host::read_ecd_events(dir.path()), InputError);  // a folder
}

TEST(EcdReader, SensorSizeFromFirstFrame) {
  TempDir dir;
  std::vector<float> gray(32 * 24, 0.5f);
  std::filesystem::create_directories(dir / "images");
  host::write_image(dir / "images/frame_0000.png", 32, 24, 1, gray);
  dir.write("images.txt", "# t path\n0.0 images/frame_0000.png\n");
  const auto size = host::ecd_sensor_size(dir.path());
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(*size, (host::SensorSize{32, 24}));
  TempDir empty;
  EXPECT_FALSE(host::ecd_sensor_size(empty.path()).has_value());
}

}  // namespace
}  // namespace e2egs::testing
