// Rendered depth against ground-truth depth frames: scales, the plane reference, correlation, bad input.

#include "host/eval/depth_eval.hpp"
#include "host/io/image_io.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

constexpr uint32_t kWidth = 24, kHeight = 16;

// A tilted wall: 2-5 m across the image.
std::vector<float> true_depth() {
  std::vector<float> d(kWidth * kHeight);
  for (uint32_t y = 0; y < kHeight; ++y)
    for (uint32_t x = 0; x < kWidth; ++x) d[y * kWidth + x] = 2.0f + 0.1f * float(x) + 0.05f * float(y);
  return d;
}

double brute_median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The ground truth at 0, 0.05, 0.1 s; the render given for 0.05 s (1 ms late) and 7.0 s (unpaired).
void write_pair(const TempDir& dir, const std::vector<float>& render) {
  std::filesystem::create_directories(dir / "gt");
  std::filesystem::create_directories(dir / "run");
  for (int k = 0; k < 3; ++k)
    host::write_image(dir / ("gt/d" + std::to_string(k) + ".exr"), kWidth, kHeight, 1, true_depth());
  dir.write("gt/depth.txt", "# timestamp filename\n0.0 d0.exr\n0.05 d1.exr\n0.1 d2.exr\n");
  host::write_image(dir / "run/depth_000000.exr", kWidth, kHeight, 1, render);
  dir.write("run/depth.txt", "0.051 depth_000000.exr\n7.0 depth_000000.exr\n");
}

TEST(DepthEval, ScoresAtTheGivenAndTheBestScaleAndSkipsPixelsWithoutDepth) {
  std::vector<float> render = true_depth();
  for (float& d : render) d *= 0.5f;  // a map at half the metric scale
  render[0] = 0.0f;                   // nothing hit
  render[1] = std::numeric_limits<float>::quiet_NaN();
  render[2] = std::numeric_limits<float>::infinity();
  render[3] = -1.0f;
  TempDir dir;
  write_pair(dir, render);

  const host::DepthEvaluation at_two = host::evaluate_depths(dir / "run/depth.txt", dir / "gt/depth.txt", 2.0);
  EXPECT_EQ(at_two.renders, 2u);
  EXPECT_EQ(at_two.groundtruth_frames, 3u);
  ASSERT_EQ(at_two.matched, 1u);
  const host::DepthFrameScore& f = at_two.frames[0];
  EXPECT_DOUBLE_EQ(f.t_render, 0.051);
  EXPECT_DOUBLE_EQ(f.t_groundtruth, 0.05);
  EXPECT_EQ(f.groundtruth, dir / "gt/d1.exr");
  EXPECT_EQ(f.pixels, size_t(kWidth * kHeight - 4));
  EXPECT_NEAR(f.median_relative_error, 0.0, 1e-6);
  EXPECT_NEAR(f.best_scale, 2.0, 1e-6);
  EXPECT_NEAR(f.median_relative_error_best, 0.0, 1e-6);
  EXPECT_NEAR(f.inverse_depth_correlation, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(at_two.median_relative_error, f.median_relative_error);

  // The plane at the median true depth, over the same pixels, by brute force.
  const std::vector<float> truth = true_depth();
  std::vector<double> kept(truth.begin() + 4, truth.end());
  const double plane = brute_median(kept);
  std::vector<double> plane_errors;
  for (double d : kept) plane_errors.push_back(std::abs(plane / d - 1.0));
  EXPECT_NEAR(f.plane_median_relative_error, brute_median(plane_errors), 1e-9);
  EXPECT_GT(f.plane_median_relative_error, 0.05);

  // At scale 1 the half-scale map is half a depth short everywhere; the best scale does not change.
  const host::DepthEvaluation at_one = host::evaluate_depths(dir / "run/depth.txt", dir / "gt/depth.txt", 1.0);
  EXPECT_NEAR(at_one.frames[0].median_relative_error, 0.5, 1e-6);
  EXPECT_NEAR(at_one.frames[0].median_relative_error_best, 0.0, 1e-6);
}

TEST(DepthEval, AMapWhoseNearIsFarCorrelatesNegatively) {
  std::vector<float> render = true_depth();
  for (float& d : render) d = 1.0f / (1.0f - 1.0f / d);  // 1/d' = 1 - 1/d: inverse depth mirrored
  TempDir dir;
  write_pair(dir, render);
  const host::DepthEvaluation e = host::evaluate_depths(dir / "run/depth.txt", dir / "gt/depth.txt");
  ASSERT_EQ(e.matched, 1u);
  EXPECT_NEAR(e.inverse_depth_correlation, -1.0, 1e-6);
  EXPECT_GT(e.median_relative_error_best, 0.01);
}

TEST(DepthEval, BadInputNamesTheFile) {
  TempDir dir;
  write_pair(dir, true_depth());
  const auto renders = dir / "run/depth.txt", truth = dir / "gt/depth.txt";
  expect_error([&] { host::evaluate_depths(renders, truth, 0.0); }, {"scale", "positive"});
  expect_error([&] { host::evaluate_depths(renders, truth, std::nan("")); }, {"scale"});
  expect_error([&] { host::evaluate_depths(renders, truth, 1.0, -1.0); }, {"max_dt"});
  expect_error([&] { host::evaluate_depths(dir / "run/none.txt", truth); }, {"none.txt"});
  dir.write("run/late.txt", "9.0 depth_000000.exr\n");
  expect_error([&] { host::evaluate_depths(dir / "run/late.txt", truth); }, {"late.txt", "max_dt"});

  host::write_image(dir / "run/big.exr", 2 * kWidth, kHeight, 1, std::vector<float>(2 * kWidth * kHeight, 1.0f));
  dir.write("run/big.txt", "0.05 big.exr\n");
  expect_error([&] { host::evaluate_depths(dir / "run/big.txt", truth); }, {"big.txt:1", "48x16", "d1.exr", "24x16"});

  host::write_image(dir / "run/rgb.exr", kWidth, kHeight, 3, std::vector<float>(3 * kWidth * kHeight, 1.0f));
  dir.write("run/rgb.txt", "0.05 rgb.exr\n");
  expect_error([&] { host::evaluate_depths(dir / "run/rgb.txt", truth); }, {"rgb.txt:1", "3 channels"});

  host::write_image(dir / "run/empty.exr", kWidth, kHeight, 1, std::vector<float>(kWidth * kHeight, 0.0f));
  dir.write("run/empty.txt", "0.05 empty.exr\n");
  expect_error([&] { host::evaluate_depths(dir / "run/empty.txt", truth); }, {"empty.txt", "no pixel"});

  dir.write("run/missing.txt", "0.05 nothing.exr\n");
  expect_error([&] { host::evaluate_depths(dir / "run/missing.txt", truth); }, {"nothing.exr"});
}

}  // namespace
}  // namespace e2egs::testing
