#include "host/edges/image_ops.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace e2egs::host {

size_t BinaryMask::count() const noexcept {
  return static_cast<size_t>(std::count(values.begin(), values.end(), uint8_t{1}));
}

std::vector<double> gaussian_kernel(double sigma) {
  if (!std::isfinite(sigma) || sigma < 0.0)
    throw std::invalid_argument("gaussian_kernel: sigma must be finite and >= 0, got " + std::to_string(sigma));
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<double> taps(2 * radius + 1);
  if (radius == 0) {
    taps[0] = 1.0;
    return taps;
  }
  for (int i = -radius; i <= radius; ++i) taps[i + radius] = std::exp(-0.5 * (i * i) / (sigma * sigma));
  const double sum = std::accumulate(taps.begin(), taps.end(), 0.0);
  for (double& t : taps) t /= sum;
  return taps;
}

ScalarMap gaussian_blur(const ScalarMap& image, double sigma) {
  const std::vector<double> taps = gaussian_kernel(sigma);
  const int radius = static_cast<int>(taps.size() / 2);
  if (radius == 0) return image;
  const int w = static_cast<int>(image.width);
  const int h = static_cast<int>(image.height);
  // Rows first, then columns; taps falling outside the image read zero.
  ScalarMap rows(image.width, image.height);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0.0;
      for (int i = std::max(-radius, -x); i <= std::min(radius, w - 1 - x); ++i)
        s += taps[i + radius] * image.values[size_t(y) * w + (x + i)];
      rows.values[size_t(y) * w + x] = s;
    }
  ScalarMap out(image.width, image.height);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0.0;
      for (int i = std::max(-radius, -y); i <= std::min(radius, h - 1 - y); ++i)
        s += taps[i + radius] * rows.values[size_t(y + i) * w + x];
      out.values[size_t(y) * w + x] = s;
    }
  return out;
}

std::optional<double> otsu_threshold(std::span<const double> values) {
  std::vector<double> v(values.begin(), values.end());
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  if (n < 2 || v.front() == v.back()) return std::nullopt;
  const double total = std::accumulate(v.begin(), v.end(), 0.0);
  double below = 0.0;  // sum of v[0..k)
  double best = -1.0;
  size_t best_k = 0;
  for (size_t k = 1; k < n; ++k) {
    below += v[k - 1];
    if (v[k - 1] == v[k]) continue;  // only split between distinct values
    const double w0 = double(k) / n;
    const double w1 = 1.0 - w0;
    const double mu0 = below / k;
    const double mu1 = (total - below) / (n - k);
    const double between = w0 * w1 * (mu0 - mu1) * (mu0 - mu1);
    if (between > best) {
      best = between;
      best_k = k;
    }
  }
  return 0.5 * (v[best_k - 1] + v[best_k]);
}

double median(std::span<const double> values) {
  if (values.empty()) throw std::invalid_argument("median of an empty set");
  std::vector<double> v(values.begin(), values.end());
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + mid);
  return 0.5 * (lower + upper);
}

double median_mad_threshold(std::span<const double> values, double k) {
  const double m = median(values);
  std::vector<double> deviation(values.size());
  std::transform(values.begin(), values.end(), deviation.begin(), [m](double v) { return std::abs(v - m); });
  return m + k * 1.4826 * median(deviation);
}

double half_sample_mode(std::span<const double> values) {
  if (values.empty()) throw std::invalid_argument("half-sample mode of an empty set");
  std::vector<double> v(values.begin(), values.end());
  std::sort(v.begin(), v.end());
  size_t first = 0, n = v.size();
  while (n > 3) {
    const size_t half = (n + 1) / 2;
    size_t best = first;
    for (size_t i = first; i + half <= first + n; ++i)
      if (v[i + half - 1] - v[i] < v[best + half - 1] - v[best]) best = i;
    first = best;
    n = half;
  }
  if (n == 3) {
    const double lower = v[first + 1] - v[first], upper = v[first + 2] - v[first + 1];
    if (lower < upper) return 0.5 * (v[first] + v[first + 1]);
    if (upper < lower) return 0.5 * (v[first + 1] + v[first + 2]);
    return v[first + 1];
  }
  return n == 2 ? 0.5 * (v[first] + v[first + 1]) : v[first];
}

namespace {

// Separable square min/max filter; `outside` is the value pixels beyond the border take.
BinaryMask square_filter(const BinaryMask& mask, uint32_t radius, bool take_max, uint8_t outside) {
  const int r = static_cast<int>(radius);
  const int w = static_cast<int>(mask.width);
  const int h = static_cast<int>(mask.height);
  auto combine = [take_max](uint8_t a, uint8_t b) { return take_max ? std::max(a, b) : std::min(a, b); };
  BinaryMask rows(mask.width, mask.height);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t acc = mask.values[size_t(y) * w + x];
      for (int i = x - r; i <= x + r; ++i)
        acc = combine(acc, (i < 0 || i >= w) ? outside : mask.values[size_t(y) * w + i]);
      rows.values[size_t(y) * w + x] = acc;
    }
  BinaryMask out(mask.width, mask.height);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t acc = rows.values[size_t(y) * w + x];
      for (int j = y - r; j <= y + r; ++j)
        acc = combine(acc, (j < 0 || j >= h) ? outside : rows.values[size_t(j) * w + x]);
      out.values[size_t(y) * w + x] = acc;
    }
  return out;
}

}  // namespace

BinaryMask dilate(const BinaryMask& mask, uint32_t radius) { return square_filter(mask, radius, true, 0); }
BinaryMask erode(const BinaryMask& mask, uint32_t radius) { return square_filter(mask, radius, false, 1); }
BinaryMask close(const BinaryMask& mask, uint32_t radius) { return erode(dilate(mask, radius), radius); }

}  // namespace e2egs::host
