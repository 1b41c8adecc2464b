// Frame lists (ECD images.txt) and the render-against-frame evaluation built on them.

#include "host/eval/frame_list.hpp"
#include "host/eval/image_eval.hpp"
#include "host/io/image_io.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace e2egs::testing {
namespace {

TEST(FrameList, ReadsTimesAndPathsRelativeToTheList) {
  TempDir dir;
  const auto list = dir.write("seq/images.txt", "# timestamp filename\n\n0.05 frames/a.png\r\n0.10 my frames/b c.png\n");
  const auto frames = host::read_frame_list(list);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[0].t, 0.05);
  EXPECT_EQ(frames[0].path, dir / "seq/frames/a.png");
  EXPECT_EQ(frames[0].line, 3u);
  EXPECT_EQ(frames[1].path, dir / "seq/my frames/b c.png");  // spaces inside a path survive
}

TEST(FrameList, ErrorsNameFileAndLine) {
  TempDir dir;
  expect_error([&] { host::read_frame_list(dir.write("a.txt", "0.1 x.png\n0.2\n")); }, {"a.txt:2:", "timestamp"});
  expect_error([&] { host::read_frame_list(dir.write("b.txt", "zero x.png\n")); }, {"b.txt:1:", "'zero'"});
  expect_error([&] { host::read_frame_list(dir.write("c.txt", "0.2 x.png\n0.1 y.png\n")); },
               {"c.txt:2:", "not later"});
  expect_error([&] { host::read_frame_list(dir / "missing.txt"); }, {"missing.txt"});
}

TEST(FrameList, WriteThenRead) {
  TempDir dir;
  host::write_frame_list(dir / "images.txt", {{0.5, "r/0.png"}, {0.75, "r/1.png"}});
  const auto frames = host::read_frame_list(dir / "images.txt");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[1].t, 0.75);
  EXPECT_EQ(frames[1].path, dir / "r/1.png");
}

// A 24x16 frame whose values are 8-bit exact, so PNG round trips lose nothing.
std::vector<float> frame_pixels(int seed, uint32_t channels = 1) {
  std::vector<float> p(24 * 16 * channels);
  for (size_t i = 0; i < p.size(); ++i) p[i] = static_cast<float>((i * 7 + static_cast<size_t>(seed) * 31) % 200 + 20) / 255.0f;
  return p;
}

std::string fmt_name(const char* prefix, int k) { return std::string(prefix) + std::to_string(k) + ".png"; }

TEST(ImageEval, PairsByTimestampAndScoresEachPair) {
  TempDir dir;
  std::filesystem::create_directories(dir / "out");
  std::string gt_list, render_list;
  for (int k = 0; k < 4; ++k) {
    host::write_image(dir / fmt_name("gt", k), 24, 16, 1, frame_pixels(k));
    gt_list += std::to_string(0.1 * k) + " " + fmt_name("gt", k) + "\n";
  }
  // Renders of frames 1 and 3 (2 ms off), the second one brighter by 10/255.
  std::vector<float> r1 = frame_pixels(1), r3 = frame_pixels(3);
  for (float& v : r3) v += 10.0f / 255.0f;
  host::write_image(dir / "out/r1.png", 24, 16, 1, r1);
  host::write_image(dir / "out/r3.png", 24, 16, 1, r3);
  render_list = "0.102 r1.png\n0.298 r3.png\n5.0 r3.png\n";
  dir.write("out/images.txt", render_list);
  dir.write("images.txt", gt_list);

  const host::ImageEvaluation e = host::evaluate_renders(dir / "out/images.txt", dir / "images.txt", 0.01);
  EXPECT_EQ(e.renders, 3u);
  EXPECT_EQ(e.groundtruth_frames, 4u);
  ASSERT_EQ(e.matched, 2u);
  EXPECT_EQ(e.frames[0].groundtruth, dir / fmt_name("gt", 1));
  EXPECT_EQ(e.frames[0].psnr, host::kPsnrCapDb);
  EXPECT_NEAR(e.frames[1].psnr, 20 * std::log10(255.0 / 10.0), 1e-3);
  EXPECT_NEAR(e.psnr, 0.5 * (e.frames[0].psnr + e.frames[1].psnr), 1e-9);
  EXPECT_NEAR(e.frames[0].ssim, 1.0, 1e-9);
  EXPECT_GT(e.psnr_corrected, 0.0);
}

TEST(ImageEval, ColourAgainstGrayAndErrors) {
  TempDir dir;
  host::write_image(dir / "gt.png", 24, 16, 3, frame_pixels(0, 3));
  host::write_image(dir / "r.png", 24, 16, 1, frame_pixels(0));
  host::write_image(dir / "small.png", 12, 8, 1, std::vector<float>(96, 0.5f));
  dir.write("images.txt", "1.0 gt.png\n");
  dir.write("r.txt", "1.0 r.png\n");
  const host::ImageEvaluation e = host::evaluate_renders(dir / "r.txt", dir / "images.txt");
  EXPECT_EQ(e.matched, 1u);  // compared in grayscale
  expect_error([&] { host::evaluate_renders(dir.write("late.txt", "2.0 r.png\n"), dir / "images.txt"); },
               {"no render lies within max_dt = 0.01 s", "late.txt"});
  expect_error([&] { host::evaluate_renders(dir.write("s.txt", "1.0 small.png\n"), dir / "images.txt"); },
               {"s.txt:1", "small.png", "12x8", "images.txt:1", "gt.png", "24x16"});
  expect_error([&] { host::evaluate_renders(dir.write("m.txt", "1.0 none.png\n"), dir / "images.txt"); },
               {"none.png"});
}

}  // namespace
}  // namespace e2egs::testing
