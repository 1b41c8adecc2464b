#include "host/eval/image_metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace e2egs::host {
namespace {

constexpr int kSsimRadius = 5;  // 11x11 window
constexpr double kSsimSigma = 1.5;
constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;
constexpr double kGamma = 2.2, kLogOffset = 0.1;

void check_same(const Image& a, const Image& b, const char* what) {
  if (a.size.width != b.size.width || a.size.height != b.size.height || a.size.channels != b.size.channels)
    throw std::invalid_argument(fmt::format("{}: images differ in size ({}x{}x{} vs {}x{}x{})", what, a.size.width,
                                            a.size.height, a.size.channels, b.size.width, b.size.height,
                                            b.size.channels));
  if (a.pixels.empty()) throw std::invalid_argument(fmt::format("{}: empty images", what));
  if (a.pixels.size() != size_t{a.size.width} * a.size.height * a.size.channels ||
      b.pixels.size() != a.pixels.size())
    throw std::invalid_argument(fmt::format("{}: pixel count does not match the image size", what));
}

std::array<double, 2 * kSsimRadius + 1> ssim_kernel() {
  std::array<double, 2 * kSsimRadius + 1> k{};
  double sum = 0.0;
  for (int i = -kSsimRadius; i <= kSsimRadius; ++i) {
    k[static_cast<size_t>(i + kSsimRadius)] = std::exp(-0.5 * i * i / (kSsimSigma * kSsimSigma));
    sum += k[static_cast<size_t>(i + kSsimRadius)];
  }
  for (double& v : k) v /= sum;
  return k;
}

// Separable valid-mode filtering of a w x h plane: (w - 10) x (h - 10) out.
std::vector<double> filter_valid(const std::vector<double>& in, size_t w, size_t h) {
  static const auto k = ssim_kernel();
  const size_t n = k.size(), ow = w - n + 1, oh = h - n + 1;
  std::vector<double> rows(ow * h), out(ow * oh);
  for (size_t y = 0; y < h; ++y)
    for (size_t x = 0; x < ow; ++x) {
      double s = 0.0;
      for (size_t i = 0; i < n; ++i) s += k[i] * in[y * w + x + i];
      rows[y * ow + x] = s;
    }
  for (size_t y = 0; y < oh; ++y)
    for (size_t x = 0; x < ow; ++x) {
      double s = 0.0;
      for (size_t i = 0; i < n; ++i) s += k[i] * rows[(y + i) * ow + x];
      out[y * ow + x] = s;
    }
  return out;
}

}  // namespace

double mean_squared_error(const Image& prediction, const Image& target) {
  check_same(prediction, target, "mean_squared_error");
  double sum = 0.0;
  for (size_t i = 0; i < prediction.pixels.size(); ++i) {
    const double d = static_cast<double>(prediction.pixels[i]) - target.pixels[i];
    sum += d * d;
  }
  return sum / static_cast<double>(prediction.pixels.size());
}

double psnr_from_mse(double mse) {
  if (!(mse > std::pow(10.0, -kPsnrCapDb / 10.0))) return kPsnrCapDb;
  return -10.0 * std::log10(mse);
}

double psnr(const Image& prediction, const Image& target) {
  return psnr_from_mse(mean_squared_error(prediction, target));
}

double ssim(const Image& prediction, const Image& target) {
  check_same(prediction, target, "ssim");
  const size_t w = prediction.size.width, h = prediction.size.height, c = prediction.size.channels;
  if (w < 2 * kSsimRadius + 1 || h < 2 * kSsimRadius + 1)
    throw std::invalid_argument(fmt::format("ssim: a {}x{} image is smaller than the 11x11 window", w, h));
  double total = 0.0;
  std::vector<double> a(w * h), b(w * h), aa(w * h), bb(w * h), ab(w * h);
  for (size_t ch = 0; ch < c; ++ch) {
    for (size_t p = 0; p < w * h; ++p) {
      a[p] = prediction.pixels[p * c + ch];
      b[p] = target.pixels[p * c + ch];
      aa[p] = a[p] * a[p];
      bb[p] = b[p] * b[p];
      ab[p] = a[p] * b[p];
    }
    const auto mu_a = filter_valid(a, w, h), mu_b = filter_valid(b, w, h);
    const auto e_aa = filter_valid(aa, w, h), e_bb = filter_valid(bb, w, h), e_ab = filter_valid(ab, w, h);
    double sum = 0.0;
    for (size_t i = 0; i < mu_a.size(); ++i) {
      const double var_a = std::max(0.0, e_aa[i] - mu_a[i] * mu_a[i]);
      const double var_b = std::max(0.0, e_bb[i] - mu_b[i] * mu_b[i]);
      const double cov_raw = e_ab[i] - mu_a[i] * mu_b[i];
      const double cov = std::copysign(std::min(std::sqrt(var_a * var_b), std::abs(cov_raw)), cov_raw);
      sum += ((2 * mu_a[i] * mu_b[i] + kC1) * (2 * cov + kC2)) /
             ((mu_a[i] * mu_a[i] + mu_b[i] * mu_b[i] + kC1) * (var_a + var_b + kC2));
    }
    total += sum / static_cast<double>(mu_a.size());
  }
  return total / static_cast<double>(c);
}

double colour_log(double x) { return std::log(std::pow(std::clamp(x, 0.0, 1.0), kGamma) + kLogOffset); }

double colour_unlog(double y) {
  return std::clamp(std::pow(std::max(0.0, std::exp(y) - kLogOffset), 1.0 / kGamma), 0.0, 1.0);
}

Image ColourCorrection::apply(const Image& prediction) const {
  Image out = prediction;
  for (float& v : out.pixels) v = static_cast<float>(colour_unlog(slope * colour_log(v) + offset));
  return out;
}

void ColourCorrectionFit::add(const Image& prediction, const Image& target) {
  check_same(prediction, target, "colour correction");
  // Sums of values shifted by the first pair seen: the variance then comes out exactly 0 for a
  // constant prediction, instead of the rounding residue of E[x^2] - E[x]^2 (log values are O(1),
  // so the shift also keeps the cancellation harmless otherwise).
  if (n_ == 0) {
    shift_x_ = colour_log(prediction.pixels[0]);
    shift_y_ = colour_log(target.pixels[0]);
  }
  for (size_t i = 0; i < prediction.pixels.size(); ++i) {
    const double x = colour_log(prediction.pixels[i]) - shift_x_, y = colour_log(target.pixels[i]) - shift_y_;
    n_ += 1;
    sx_ += x;
    sy_ += y;
    sxx_ += x * x;
    sxy_ += x * y;
  }
}

ColourCorrection ColourCorrectionFit::result() const {
  if (n_ == 0) throw std::invalid_argument("colour correction: no pixels to fit");
  const double mx = sx_ / n_, my = sy_ / n_;
  const double var = sxx_ / n_ - mx * mx, cov = sxy_ / n_ - mx * my;
  ColourCorrection c;
  // Below a log-domain spread of 1e-6 the prediction is constant for all purposes.
  if (var > 1e-12) c.slope = cov / var;
  c.offset = (my + shift_y_) - c.slope * (mx + shift_x_);
  return c;
}

ColourCorrection fit_colour_correction(std::span<const Image> predictions, std::span<const Image> targets) {
  if (predictions.empty() || predictions.size() != targets.size())
    throw std::invalid_argument(fmt::format("fit_colour_correction: {} predictions for {} targets",
                                            predictions.size(), targets.size()));
  ColourCorrectionFit fit;
  for (size_t k = 0; k < predictions.size(); ++k) fit.add(predictions[k], targets[k]);
  return fit.result();
}

Image clamp_unit(const Image& image) {
  Image out = image;
  for (float& v : out.pixels) v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
  return out;
}

Image to_grayscale(const Image& image) {
  const uint32_t c = image.size.channels;
  if (c == 1) return image;
  Image out;
  out.size = {image.size.width, image.size.height, 1};
  const size_t n = size_t{image.size.width} * image.size.height;
  out.pixels.resize(n);
  for (size_t p = 0; p < n; ++p) {
    const float* v = &image.pixels[p * c];
    // Two channels are gray + alpha; three or more are RGB(A).
    out.pixels[p] = c < 3 ? v[0] : 0.299f * v[0] + 0.587f * v[1] + 0.114f * v[2];
  }
  return out;
}

}  // namespace e2egs::host
