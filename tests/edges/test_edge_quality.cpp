#include "host/edges/edge_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::BinaryMask;

BinaryMask column(uint32_t w, uint32_t h, uint32_t x, uint32_t y0, uint32_t y1) {
  BinaryMask m(w, h);
  for (uint32_t y = y0; y < y1; ++y) m.at(x, y) = 1;
  return m;
}

std::vector<uint32_t> marked_columns(const BinaryMask& m) {
  std::vector<uint32_t> out;
  for (uint32_t x = 0; x < m.width; ++x) {
    uint32_t n = 0;
    for (uint32_t y = 0; y < m.height; ++y) n += m.at(x, y);
    if (n == m.height) out.push_back(x);
    else EXPECT_EQ(n, 0u) << "column " << x << " partly marked";
  }
  return out;
}

TEST(EdgeQuality, ScoresOnHandMadeMasks) {
  const BinaryMask truth = column(10, 10, 5, 0, 10);
  // Shifted by one pixel, plus two stray pixels.
  BinaryMask shifted = column(10, 10, 6, 0, 10);
  shifted.at(0, 0) = shifted.at(0, 9) = 1;
  auto s = host::score_edges(shifted, truth, 1);
  EXPECT_EQ(s.predicted, 12u);
  EXPECT_EQ(s.ground_truth, 10u);
  EXPECT_EQ(s.correct_predicted, 10u);
  EXPECT_EQ(s.recalled_ground_truth, 10u);
  EXPECT_DOUBLE_EQ(s.precision, 10.0 / 12.0);
  EXPECT_DOUBLE_EQ(s.recall, 1.0);
  EXPECT_DOUBLE_EQ(s.f1, 10.0 / 11.0);
  s = host::score_edges(shifted, truth, 0);  // no tolerance: the shift misses everything
  EXPECT_EQ(s.precision, 0.0);
  EXPECT_EQ(s.recall, 0.0);
  EXPECT_EQ(s.f1, 0.0);

  // Half the line found: the tolerance also credits the GT pixel next to the last found one.
  const BinaryMask half = column(10, 10, 5, 0, 5);
  s = host::score_edges(half, truth, 0);
  EXPECT_DOUBLE_EQ(s.precision, 1.0);
  EXPECT_DOUBLE_EQ(s.recall, 0.5);
  EXPECT_DOUBLE_EQ(s.f1, 2.0 / 3.0);
  s = host::score_edges(half, truth, 1);
  EXPECT_DOUBLE_EQ(s.recall, 0.6);
  EXPECT_DOUBLE_EQ(s.f1, 0.75);
  // Tolerance is the Chebyshev distance: a diagonal neighbour is within 1.
  BinaryMask diagonal(10, 10);
  diagonal.at(6, 3) = 1;
  EXPECT_DOUBLE_EQ(host::score_edges(diagonal, column(10, 10, 5, 4, 5), 1).f1, 1.0);
}

TEST(EdgeQuality, EmptyConventionsAndSizeCheck) {
  const BinaryMask truth = column(8, 8, 3, 0, 8), empty(8, 8);
  auto s = host::score_edges(empty, truth);
  EXPECT_EQ(s.precision, 1.0);
  EXPECT_EQ(s.recall, 0.0);
  EXPECT_EQ(s.f1, 0.0);
  s = host::score_edges(empty, empty);
  EXPECT_EQ(s.f1, 1.0);
  s = host::score_edges(truth, empty);
  EXPECT_EQ(s.precision, 0.0);
  EXPECT_EQ(s.recall, 1.0);
  EXPECT_THROW(host::score_edges(BinaryMask(8, 9), truth), std::invalid_argument);
}

// A step in depth marks both pixels of the pair, for a relative jump above 5 % only.
TEST(EdgeQuality, DepthDiscontinuities) {
  const uint32_t w = 10, h = 6;
  auto step = [&](double jump, uint32_t at) {
    std::vector<float> d(w * h);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) d[y * w + x] = float(x < at ? 2.0 : 2.0 * (1.0 + jump));
    return d;
  };
  EXPECT_EQ(marked_columns(host::ground_truth_edges(w, h, step(0.06, 5), {})), (std::vector<uint32_t>{4, 5}));
  EXPECT_TRUE(marked_columns(host::ground_truth_edges(w, h, step(0.04, 5), {})).empty());
  // A jump into the far side is the same edge as into the near side (relative to the nearer).
  EXPECT_EQ(marked_columns(host::ground_truth_edges(w, h, step(-0.06, 5), {})), (std::vector<uint32_t>{4, 5}));
  std::vector<float> ramp(w * h), invalid = step(0.5, 5);
  for (uint32_t i = 0; i < w * h; ++i) ramp[i] = float(1.0 + 0.04 * (i % w));  // < 4 % per pixel
  EXPECT_EQ(host::ground_truth_edges(w, h, ramp, {}).count(), 0u);
  for (uint32_t i = 0; i < w * h; ++i)
    if (i % w >= 5) invalid[i] = 0.0f;  // no depth there: no edge against it
  EXPECT_EQ(host::ground_truth_edges(w, h, invalid, {}).count(), 0u);
}

// log(0.801 / 0.201) = 1.38 across one pixel gives |grad L| = 0.69 at the two pixels beside the
// step; a steady 0.1 per pixel stays under the 0.2 threshold.
TEST(EdgeQuality, LogIntensityGradientsAndUnion) {
  const uint32_t w = 12, h = 7;
  std::vector<float> step(w * h), gentle(w * h), depth(w * h);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      step[y * w + x] = x < 5 ? 0.2f : 0.8f;
      gentle[y * w + x] = float(0.2 * std::exp(0.1 * x) - 1e-3);
      depth[y * w + x] = x < 9 ? 1.0f : 3.0f;
    }
  EXPECT_EQ(marked_columns(host::ground_truth_edges(w, h, {}, step)), (std::vector<uint32_t>{4, 5}));
  EXPECT_EQ(host::ground_truth_edges(w, h, {}, gentle).count(), 0u);
  host::EdgeGroundTruthParams low;
  low.log_gradient = 0.09;  // now the gentle slope (0.1 per pixel inside) counts
  EXPECT_EQ(marked_columns(host::ground_truth_edges(w, h, {}, gentle, low)),
            (std::vector<uint32_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(marked_columns(host::ground_truth_edges(w, h, depth, step)), (std::vector<uint32_t>{4, 5, 8, 9}));
  EXPECT_THROW(host::ground_truth_edges(w, h, {}, {}), std::invalid_argument);
  EXPECT_THROW(host::ground_truth_edges(w, h, std::vector<float>(5), {}), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
