#include "host/io/atomic_write.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

namespace e2egs::testing {
namespace {

TEST(ImageIo, ExrKeepsRawSignedFloats) {
  TempDir dir;
  const std::vector<float> values = {-0.4f, 0.0f, 0.2f, 1e6f, -3.5f, 0.125f};
  host::write_signed_map(dir / "map.exr", 3, 2, values);
  const host::Image image = host::read_image(dir / "map.exr");
  EXPECT_EQ(image.size.width, 3u);
  EXPECT_EQ(image.size.height, 2u);
  EXPECT_EQ(image.size.channels, 1u);
  EXPECT_EQ(image.pixels, values);
}

TEST(ImageIo, PngIsADivergingColourMap) {
  TempDir dir;
  const std::vector<float> values = {-1.0f, 0.0f, 1.0f, 0.0f};
  host::write_signed_map(dir / "map.png", 2, 2, values);
  const host::Image image = host::read_image(dir / "map.png");
  ASSERT_EQ(image.size.channels, 3u);
  auto rgb = [&](size_t i) {
    return std::vector<float>(image.pixels.begin() + 3 * i, image.pixels.begin() + 3 * i + 3);
  };
  EXPECT_EQ(rgb(0), (std::vector<float>{0, 0, 1}));  // negative: blue
  EXPECT_EQ(rgb(1), (std::vector<float>{1, 1, 1}));  // zero: white
  EXPECT_EQ(rgb(2), (std::vector<float>{1, 0, 0}));  // positive: red
}

TEST(AtomicWrite, FailedWriteLeavesNothingBehind) {
  TempDir dir;
  EXPECT_THROW(host::write_atomically(dir / "out.exr",
                                      [](const std::filesystem::path& tmp) {
                                        std::ofstream(tmp) << "partial";
                                        throw std::runtime_error("interrupted");
                                      }),
               std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(AtomicWrite, RefusesMissingFolderAndFolders) {
  TempDir dir;
  EXPECT_THROW(host::check_writable(dir / "missing/out.png"), host::InputError);
  EXPECT_THROW(host::check_writable(dir.path()), host::InputError);
  EXPECT_NO_THROW(host::check_writable(dir / "out.png"));
}

TEST(ImageIo, RobustScaleIgnoresAFewHotPixels) {
  std::vector<float> v(1000, 1.0f);
  v[0] = 1000.0f;
  EXPECT_FLOAT_EQ(host::robust_signed_scale(v), 1.0f);
  EXPECT_FLOAT_EQ(host::robust_signed_scale(std::vector<float>(10, 0.0f)), 1.0f);
}

}  // namespace
}  // namespace e2egs::testing
