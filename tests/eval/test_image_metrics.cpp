// PSNR, SSIM and EventNeRF's colour correction against values worked out by hand or by a direct
// (non-separable) evaluation of the definition.

#include "host/eval/image_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace e2egs::testing {
namespace {

using host::Image;

Image constant(uint32_t w, uint32_t h, float v, uint32_t channels = 1) {
  return {{w, h, channels}, std::vector<float>(size_t{w} * h * channels, v)};
}

// Smooth texture plus noise, values inside [0.05, 0.95].
Image textured(uint32_t w, uint32_t h, uint32_t seed, uint32_t channels = 1) {
  Image im = constant(w, h, 0, channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (uint32_t c = 0; c < channels; ++c)
        im.pixels[(size_t{y} * w + x) * channels + c] =
            0.5f + 0.3f * std::sin(0.4f * x + 0.1f * c) * std::cos(0.3f * y) + u(rng);
  return im;
}

Image shifted_right(const Image& im, uint32_t d) {
  Image out = im;
  const uint32_t w = im.size.width, c = im.size.channels;
  for (uint32_t y = 0; y < im.size.height; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (uint32_t k = 0; k < c; ++k)
        out.pixels[(size_t{y} * w + x) * c + k] = im.pixels[(size_t{y} * w + (x >= d ? x - d : 0)) * c + k];
  return out;
}

// SSIM straight from the definition: an explicit 11x11 window at every valid position.
double ssim_direct(const Image& a, const Image& b) {
  double g[11], sum = 0;
  for (int i = 0; i < 11; ++i) sum += g[i] = std::exp(-0.5 * (i - 5) * (i - 5) / 2.25);
  const uint32_t w = a.size.width, h = a.size.height;
  double total = 0;
  for (uint32_t y0 = 0; y0 + 11 <= h; ++y0)
    for (uint32_t x0 = 0; x0 + 11 <= w; ++x0) {
      double ma = 0, mb = 0, aa = 0, bb = 0, ab = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          const double wt = g[i] * g[j] / (sum * sum);
          const double va = a.pixels[(y0 + j) * w + x0 + i], vb = b.pixels[(y0 + j) * w + x0 + i];
          ma += wt * va;
          mb += wt * vb;
          aa += wt * va * va;
          bb += wt * vb * vb;
          ab += wt * va * vb;
        }
      const double c1 = 1e-4, c2 = 9e-4;
      total += (2 * ma * mb + c1) * (2 * (ab - ma * mb) + c2) /
               ((ma * ma + mb * mb + c1) * (aa - ma * ma + bb - mb * mb + c2));
    }
  return total / ((w - 10.0) * (h - 10.0));
}

TEST(Psnr, KnownMseAndTheCapForIdenticalImages) {
  const Image a = constant(16, 12, 0.5f), b = constant(16, 12, 0.6f);
  EXPECT_NEAR(host::mean_squared_error(a, b), 0.01, 1e-8);
  EXPECT_NEAR(host::psnr(a, b), 20.0, 1e-5);
  EXPECT_NEAR(host::psnr_from_mse(1e-3), 30.0, 1e-12);
  EXPECT_EQ(host::psnr(a, a), host::kPsnrCapDb);
  EXPECT_EQ(host::psnr_from_mse(0.0), host::kPsnrCapDb);
  EXPECT_THROW(host::psnr(a, constant(16, 13, 0.5f)), std::invalid_argument);
  EXPECT_THROW(host::psnr(a, constant(16, 12, 0.5f, 3)), std::invalid_argument);
}

TEST(Ssim, IdenticalIsOneAndShiftedIsLess) {
  const Image a = textured(48, 40, 1);
  EXPECT_NEAR(host::ssim(a, a), 1.0, 1e-12);
  const Image b = shifted_right(a, 1);
  const double s = host::ssim(a, b);
  EXPECT_LT(s, 0.95);
  EXPECT_GT(s, 0.0);
  EXPECT_DOUBLE_EQ(host::ssim(a, b), host::ssim(b, a));
  EXPECT_LT(host::ssim(a, shifted_right(a, 3)), s);
}

TEST(Ssim, MatchesTheDefinitionWindowByWindow) {
  const Image a = textured(30, 24, 2), b = textured(30, 24, 3);
  EXPECT_NEAR(host::ssim(a, b), ssim_direct(a, b), 1e-10);
  const Image c = shifted_right(a, 2);
  EXPECT_NEAR(host::ssim(a, c), ssim_direct(a, c), 1e-10);
}

TEST(Ssim, ConstantImagesReduceToTheLuminanceTerm) {
  const double x = 0.3, y = 0.7;
  const double expected = (2 * x * y + 1e-4) / (x * x + y * y + 1e-4);
  EXPECT_NEAR(host::ssim(constant(20, 20, 0.3f), constant(20, 20, 0.7f)), expected, 1e-6);
}

TEST(Ssim, ChannelsAreAveragedAndSmallImagesRejected) {
  const Image a = textured(24, 24, 4, 3), b = shifted_right(a, 1);
  double mean = 0;
  for (uint32_t c = 0; c < 3; ++c) {
    Image pa = constant(24, 24, 0), pb = constant(24, 24, 0);
    for (size_t p = 0; p < pa.pixels.size(); ++p) {
      pa.pixels[p] = a.pixels[p * 3 + c];
      pb.pixels[p] = b.pixels[p * 3 + c];
    }
    mean += host::ssim(pa, pb) / 3;
  }
  EXPECT_NEAR(host::ssim(a, b), mean, 1e-12);
  EXPECT_THROW(host::ssim(constant(10, 20, 0.5f), constant(10, 20, 0.5f)), std::invalid_argument);
  EXPECT_NO_THROW(host::ssim(constant(11, 11, 0.5f), constant(11, 11, 0.5f)));
}

TEST(ColourCorrection, RecoversAKnownAffineInTheLogDomain) {
  // Ground truth in [0.1, 0.8]; the prediction is log-affine in it: y_gt = A y_pred + B.
  const double A = 1.25, B = 0.1;
  std::vector<Image> gt, pred;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.1f, 0.8f);
  for (int k = 0; k < 3; ++k) {
    Image g = constant(32, 24, 0);
    for (float& v : g.pixels) v = u(rng);
    Image p = g;
    for (float& v : p.pixels) v = static_cast<float>(host::colour_unlog((host::colour_log(v) - B) / A));
    gt.push_back(g);
    pred.push_back(p);
  }
  const host::ColourCorrection c = host::fit_colour_correction(pred, gt);
  EXPECT_NEAR(c.slope, A, 1e-5);
  EXPECT_NEAR(c.offset, B, 1e-5);
  for (int k = 0; k < 3; ++k) {
    const Image corrected = c.apply(pred[k]);
    for (size_t i = 0; i < corrected.pixels.size(); ++i) ASSERT_NEAR(corrected.pixels[i], gt[k].pixels[i], 1e-4);
    EXPECT_GT(host::psnr(corrected, gt[k]), 70.0);
    EXPECT_LT(host::psnr(pred[k], gt[k]), 40.0);
  }
}

TEST(ColourCorrection, LogDomainAndDegenerateFits) {
  EXPECT_NEAR(host::colour_log(0.0), std::log(0.1), 1e-15);
  EXPECT_NEAR(host::colour_log(1.0), std::log(1.1), 1e-15);
  // exp(log(0.1)) - 0.1 leaves ~1e-17, which the 1/2.2 power lifts to ~1e-8 at x = 0.
  for (double x : {0.0, 0.01, 0.3, 0.99, 1.0}) EXPECT_NEAR(host::colour_unlog(host::colour_log(x)), x, 1e-7);
  EXPECT_EQ(host::colour_unlog(10.0), 1.0);  // clamped
  EXPECT_EQ(host::colour_unlog(-10.0), 0.0);
  // A constant prediction: slope 1, offset matching the means.
  const std::vector<Image> pred = {constant(12, 12, 0.4f)}, gt = {textured(12, 12, 5)};
  const host::ColourCorrection c = host::fit_colour_correction(pred, gt);
  EXPECT_EQ(c.slope, 1.0);
  double mean = 0;
  for (float v : gt[0].pixels) mean += host::colour_log(v) / static_cast<double>(gt[0].pixels.size());
  EXPECT_NEAR(c.offset, mean - host::colour_log(0.4f), 1e-9);
  EXPECT_THROW(host::fit_colour_correction(std::vector<Image>{}, std::vector<Image>{}), std::invalid_argument);
  EXPECT_THROW(host::ColourCorrectionFit().result(), std::invalid_argument);
}

TEST(ImageHelpers, ClampAndGrayscale) {
  Image rgb{{2, 1, 3}, {1.0f, 0.0f, 0.0f, 2.0f, -1.0f, 0.5f}};
  const Image clamped = host::clamp_unit(rgb);
  EXPECT_EQ(clamped.pixels[3], 1.0f);
  EXPECT_EQ(clamped.pixels[4], 0.0f);
  const Image gray = host::to_grayscale(clamped);
  EXPECT_EQ(gray.size.channels, 1u);
  EXPECT_NEAR(gray.pixels[0], 0.299f, 1e-6);
  EXPECT_NEAR(gray.pixels[1], 0.299f + 0.114f * 0.5f, 1e-6);
}

}  // namespace
}  // namespace e2egs::testing
