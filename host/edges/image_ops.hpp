#pragma once
// Small image operations shared by the edge-map reference, its baselines and the quality study, in
// double precision: separable Gaussian blur, Otsu and median/MAD thresholds, binary morphology.
//
// Images are row-major with width and height; integer coordinates are pixel centres (OpenCV).
// Everything here is a CPU reference the GPU kernels are tested against, so each operation is the
// plain textbook definition, with borders handled as stated.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace e2egs::host {

// One channel of doubles.
struct ScalarMap {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<double> values;  // row-major, width * height

  ScalarMap() = default;
  ScalarMap(uint32_t w, uint32_t h, double fill = 0.0) : width(w), height(h), values(size_t{w} * h, fill) {}
  size_t pixels() const noexcept { return size_t{width} * height; }
  double& at(uint32_t x, uint32_t y) { return values[size_t{y} * width + x]; }
  double at(uint32_t x, uint32_t y) const { return values[size_t{y} * width + x]; }
};

// One channel of 0/1 bytes.
struct BinaryMask {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> values;  // row-major, 0 or 1

  BinaryMask() = default;
  BinaryMask(uint32_t w, uint32_t h, uint8_t fill = 0) : width(w), height(h), values(size_t{w} * h, fill) {}
  size_t pixels() const noexcept { return size_t{width} * height; }
  uint8_t& at(uint32_t x, uint32_t y) { return values[size_t{y} * width + x]; }
  uint8_t at(uint32_t x, uint32_t y) const { return values[size_t{y} * width + x]; }
  size_t count() const noexcept;  // pixels set
};

// Normalised 1D Gaussian taps, radius ceil(3 sigma), summing to 1; sigma = 0 gives the single tap
// {1} (no blur). Throws std::invalid_argument for a negative or non-finite sigma.
std::vector<double> gaussian_kernel(double sigma);

// Separable Gaussian blur with zero padding outside the image (the kernel is not renormalised at
// the border, so a constant image darkens there: that is what "zero padding" means, and it keeps
// the blur linear and the same for every pixel).
ScalarMap gaussian_blur(const ScalarMap& image, double sigma);

// Otsu's threshold, exact: the values are sorted and every split between two distinct values is
// tried; the one maximising the between-class variance w0 w1 (mu0 - mu1)^2 wins (the first on a
// tie) and the threshold returned is the midpoint of the two values either side of it, so the
// upper class is exactly {v > threshold}. Empty when the values take fewer than two distinct
// values (there is no split). Invariant under a positive scale of the values (up to rounding).
std::optional<double> otsu_threshold(std::span<const double> values);

// Median (mean of the two middle values for an even count). Throws for an empty input.
double median(std::span<const double> values);

// median + k * 1.4826 * MAD, MAD = median |v - median|; 1.4826 makes the MAD a consistent
// estimate of the standard deviation for Gaussian data, so k reads as "k sigmas above typical".
// When more than half of the values are equal the MAD is 0 and the threshold is the median.
double median_mad_threshold(std::span<const double> values, double k);

// Half-sample mode (Bickel and Fruehwirth 2006): sort, then repeatedly keep the ceil(n/2)
// consecutive values of smallest range (the first on a tie) until three or fewer remain; of
// three, the mean of the closer pair (the middle value when both gaps are equal); of one or two,
// their mean. A robust estimate of the densest point of a sample that needs no bin width and is
// not moved by a minority of values far from it. Throws for an empty input.
double half_sample_mode(std::span<const double> values);

// Binary morphology with a (2r+1) x (2r+1) square structuring element. Outside the image counts as
// background for dilation and as foreground for erosion, so that closing = erode(dilate(.)) never
// removes a pixel (closing is extensive) and does not eat the image border.
BinaryMask dilate(const BinaryMask& mask, uint32_t radius);
BinaryMask erode(const BinaryMask& mask, uint32_t radius);
BinaryMask close(const BinaryMask& mask, uint32_t radius);

}  // namespace e2egs::host
