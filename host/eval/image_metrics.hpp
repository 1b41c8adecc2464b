#pragma once
// Novel-view metrics on images with values in [0, 1] (host::Image: row-major, interleaved
// channels): PSNR, SSIM, and EventNeRF's linear colour correction, which removes the unknown
// global response an event camera leaves (events measure only log-brightness changes, so a
// reconstruction's absolute brightness and contrast are not observable).
//
// Choices, fixed here so that numbers compare across runs:
//  - PSNR = 10 log10(1 / MSE), over every pixel and channel. Identical images (MSE = 0) would give
//    +infinity, which JSON cannot hold and which would make a mean over frames infinite, so PSNR
//    is capped at kPsnrCapDb = 100 dB (MSE 1e-10): identical images, and any pair closer than
//    that, report 100 dB. Reconstructions score 15-40 dB, far from the cap.
//  - SSIM (Wang et al. 2004, as mip-NeRF's compute_ssim): 11x11 Gaussian window, sigma 1.5,
//    normalised; C1 = 0.01^2, C2 = 0.03^2 (peak 1); VALID windows only (no padding, as Wang's
//    reference MATLAB code and mip-NeRF filter), so images need at least 11x11 pixels; variances
//    clamped at 0 and the covariance at sqrt(var_a var_b) against rounding; the mean of the SSIM
//    map, averaged over channels.
//  - Colour correction (EventNeRF): y = log(x^2.2 + 0.1) for x in [0, 1]; one slope A and offset B
//    over all evaluated pixels of all frames, least squares of y_gt on y_prediction; the corrected
//    prediction is (max(0, exp(A y + B) - 0.1))^(1 / 2.2), clamped to [0, 1] (a corrected value
//    above 1 is no more attainable than it would be in a saved 8-bit image).

#include "host/io/image_io.hpp"

#include <span>
#include <vector>

namespace e2egs::host {

inline constexpr double kPsnrCapDb = 100.0;

// Mean squared error over all values. Throws std::invalid_argument for different sizes or
// channel counts, or empty images.
double mean_squared_error(const Image& prediction, const Image& target);
// 10 log10(1 / mse), at most kPsnrCapDb.
double psnr_from_mse(double mse);
double psnr(const Image& prediction, const Image& target);

// Throws std::invalid_argument for different sizes or channel counts, or a side below 11.
double ssim(const Image& prediction, const Image& target);

// The EventNeRF log domain and its inverse (the inverse clamps to [0, 1]).
double colour_log(double x);
double colour_unlog(double y);

struct ColourCorrection {
  double slope = 1.0;   // A
  double offset = 0.0;  // B
  // The corrected prediction (same size and channels).
  Image apply(const Image& prediction) const;
};

// Least squares of colour_log(target) on colour_log(prediction) over every value of every pair
// added (inputs clamped to [0, 1] first), accumulated so that frames can be streamed rather than
// held in memory. A constant prediction leaves A undetermined: A = 1 and B matches the means.
class ColourCorrectionFit {
 public:
  // Throws std::invalid_argument for a size or channel mismatch.
  void add(const Image& prediction, const Image& target);
  // Throws std::invalid_argument when nothing was added.
  ColourCorrection result() const;

 private:
  double shift_x_ = 0, shift_y_ = 0;
  double n_ = 0, sx_ = 0, sy_ = 0, sxx_ = 0, sxy_ = 0;
};
// The fit over predictions[k] / targets[k] pairs (equal counts, at least one).
ColourCorrection fit_colour_correction(std::span<const Image> predictions, std::span<const Image> targets);

// Values clamped to [0, 1]; RGB(A) to one channel when asked (Rec. 601 luma, alpha dropped), so a
// grayscale render can be compared with a colour frame.
Image clamp_unit(const Image& image);
Image to_grayscale(const Image& image);

}  // namespace e2egs::host
