#include "host/edges/image_ops.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

namespace e2egs::testing {
namespace {

using host::BinaryMask;
using host::ScalarMap;

TEST(EdgeImageOps, GaussianKernelRadiusAndNormalisation) {
  for (double sigma : {0.5, 1.0, 1.2, 2.5}) {
    const std::vector<double> taps = host::gaussian_kernel(sigma);
    EXPECT_EQ(taps.size(), 2 * size_t(std::ceil(3 * sigma)) + 1) << sigma;
    EXPECT_NEAR(std::accumulate(taps.begin(), taps.end(), 0.0), 1.0, 1e-15) << sigma;
    for (size_t i = 0; i < taps.size(); ++i) EXPECT_EQ(taps[i], taps[taps.size() - 1 - i]);
  }
  EXPECT_EQ(host::gaussian_kernel(0.0), std::vector<double>{1.0});
  EXPECT_THROW(host::gaussian_kernel(-1.0), std::invalid_argument);
}

// A delta blurs to the outer product of the taps; at a corner, zero padding leaves only the
// taps that fall inside the image.
TEST(EdgeImageOps, BlurIsSeparableWithZeroPadding) {
  const double sigma = 1.3;
  const std::vector<double> taps = host::gaussian_kernel(sigma);
  const int r = int(taps.size() / 2);
  ScalarMap delta(21, 17);
  delta.at(10, 8) = 1.0;
  const ScalarMap blurred = host::gaussian_blur(delta, sigma);
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      EXPECT_NEAR(blurred.at(10 + dx, 8 + dy), taps[dx + r] * taps[dy + r], 1e-16);
  EXPECT_EQ(blurred.at(10 + r + 1, 8), 0.0);

  const ScalarMap ones = host::gaussian_blur(ScalarMap(21, 17, 1.0), sigma);
  const double inner = std::accumulate(taps.begin() + r, taps.end(), 0.0);  // taps 0..r
  EXPECT_NEAR(ones.at(0, 0), inner * inner, 1e-15);
  EXPECT_NEAR(ones.at(10, 8), 1.0, 1e-15);
}

TEST(EdgeImageOps, OtsuSplitsABimodalSetBetweenTheModes) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> low(1.0, 0.1), high(5.0, 0.3);
  std::vector<double> values;
  double low_max = -1e9, high_min = 1e9;
  for (int i = 0; i < 700; ++i) low_max = std::max(low_max, values.emplace_back(low(rng)));
  for (int i = 0; i < 300; ++i) high_min = std::min(high_min, values.emplace_back(high(rng)));
  ASSERT_LT(low_max, high_min);  // the modes do not overlap for this seed
  const auto t = host::otsu_threshold(values);
  ASSERT_TRUE(t.has_value());
  EXPECT_GT(*t, low_max);
  EXPECT_LT(*t, high_min);
  // Scaling the values scales the threshold (relative 1e-12).
  std::vector<double> scaled = values;
  for (double& v : scaled) v *= 37.5;
  EXPECT_NEAR(*host::otsu_threshold(scaled), 37.5 * *t, 1e-12 * 37.5 * *t);
  // No split without two distinct values.
  EXPECT_FALSE(host::otsu_threshold(std::vector<double>(5, 2.0)).has_value());
  EXPECT_FALSE(host::otsu_threshold(std::vector<double>{}).has_value());
  EXPECT_DOUBLE_EQ(*host::otsu_threshold(std::vector<double>{1.0, 3.0}), 2.0);
}

TEST(EdgeImageOps, MedianAndMad) {
  const std::vector<double> v{4.0, 100.0, 1.0, 3.0, 2.0};
  EXPECT_EQ(host::median(v), 3.0);
  EXPECT_EQ(host::median(std::vector<double>{4.0, 1.0, 3.0, 2.0}), 2.5);
  // |v - 3| = {1, 97, 2, 0, 1}: MAD 1.
  EXPECT_DOUBLE_EQ(host::median_mad_threshold(v, 2.0), 3.0 + 2.0 * 1.4826);
  EXPECT_THROW(host::median(std::vector<double>{}), std::invalid_argument);
}

// Half-sample mode: {1, 2, 2.1, 2.2, 9, 10}: keep 3 of 6 with the smallest range (2, 2.1, 2.2),
// then of three the pair with the smaller gap (equal gaps: the middle value). The two far values
// do not move it, where they pull the mean to 4.4 and the median to 2.15.
TEST(EdgeImageOps, HalfSampleMode) {
  EXPECT_NEAR(host::half_sample_mode(std::vector<double>{10.0, 2.1, 1.0, 9.0, 2.2, 2.0}), 2.1, 1e-12);
  EXPECT_DOUBLE_EQ(host::half_sample_mode(std::vector<double>{5.0, 1.0, 1.5}), 1.25);
  EXPECT_DOUBLE_EQ(host::half_sample_mode(std::vector<double>{3.0, 1.0}), 2.0);
  EXPECT_DOUBLE_EQ(host::half_sample_mode(std::vector<double>{7.0}), 7.0);
  // A cluster of 60 % of the values peaked at 0 (density growing towards it) and a wide spread of
  // 40 % above it: the mode stays at the peak, the median moves to 0.63.
  std::vector<double> v;
  for (int i = -30; i < 30; ++i) v.push_back(0.5 * (i < 0 ? -1.0 : 1.0) * (i / 30.0) * (i / 30.0));
  for (int i = 0; i < 40; ++i) v.push_back(1.0 + 0.25 * i);
  EXPECT_NEAR(host::half_sample_mode(v), 0.0, 0.02);
  EXPECT_THROW(host::half_sample_mode(std::vector<double>{}), std::invalid_argument);
}

// A row kept more than the closing radius away from the border: closing, like OpenCV's, joins a
// line ending within r of the border to it (outside counts as foreground for the erosion).
BinaryMask row_with_gap(uint32_t gap_begin, uint32_t gap_end) {
  BinaryMask m(24, 11);
  for (uint32_t x = 5; x < 19; ++x)
    if (x < gap_begin || x >= gap_end) m.at(x, 5) = 1;
  return m;
}

TEST(EdgeImageOps, ClosingFillsAOnePixelGapAndNothingElse) {
  const BinaryMask gap = row_with_gap(9, 10);
  const BinaryMask closed = host::close(gap, 1);
  EXPECT_EQ(closed.at(9, 5), 1);
  EXPECT_EQ(closed.count(), gap.count() + 1);  // exactly the gap, the line does not thicken
  // A three-pixel gap is wider than a radius-1 closing can bridge, radius 2 bridges it.
  const BinaryMask wide = row_with_gap(8, 11);
  EXPECT_EQ(host::close(wide, 1).values, wide.values);
  EXPECT_EQ(host::close(wide, 2).count(), wide.count() + 3);
}

TEST(EdgeImageOps, MorphologyBorders) {
  const BinaryMask full(8, 6, 1);
  EXPECT_EQ(host::erode(full, 2).count(), full.pixels());  // outside counts as foreground
  BinaryMask corner(8, 6);
  corner.at(0, 0) = 1;
  const BinaryMask d = host::dilate(corner, 1);
  EXPECT_EQ(d.count(), 4u);  // outside counts as background: the 3x3 square clipped to 2x2
  EXPECT_EQ(host::erode(d, 1).values, corner.values);  // so closing gives back the lone pixel
}

}  // namespace
}  // namespace e2egs::testing
