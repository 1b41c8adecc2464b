#pragma once
// CPU double-precision reference of event synthesis and the E2EGS loss, with their backward
// passes. Conventions (binding for the GPU):
//
// Event synthesis from renders I0 (window start) and I1 (window end): E_hat = L(I1) - L(I0), with
//   kLinLog: x = 255 I; L = x ln(20) / 20 for x < 20, ln x from 20 up (continuous at 20, with a
//            kink: slopes ln(20)/20 and 1/20 per unit x);
//   kLog:    L = log(kLogEpsilon + I).
// Loss against a measured event map E, edge map M in [0, 1] and mask m in {0, 1} (an empty mask
// means all ones; |Omega| = sum of m):
//   w = 1 + beta M,  L_edge = (1 / |Omega|) sum_x m w (E_hat - E)^2,
//   SSIM(x) from 11 x 11 Gaussian windows (sigma 1.5, normalised), zero padding, same size (as
//   3DGS's conv2d with padding 5), C1 = 0.01^2, C2 = 0.03^2, over the WHOLE image: masked pixels
//   still enter their unmasked neighbours' windows; only their own SSIM terms are dropped (and a
//   NaN at a masked pixel leaves L_edge finite, but reaches SSIM within 5 px).
//   L_dssim = 1 - (1 / |Omega|) sum_x m SSIM(x),  L = (1 - lambda) L_edge + lambda L_dssim.
//   With blur_share gamma > 0, L_edge = (1 / |Omega|) sum_x m w ((1 - gamma) (E_hat - E)^2 +
//   gamma kappa (G*(E_hat - E))^2), G the SSIM window's blur (the whole image, zero padding) and
//   kappa = 1 / sum of the 1D taps squared.
//   With |Omega| = 0 every term is 0 and so is every gradient.
// Backward: SSIM's statistics are blurs, and the zero-padded blur with a symmetric kernel is its
// own adjoint, so dL/dE_hat is three blurs of per-pixel partial derivatives (FACTS section 6).

#include "tests/reference/splat_reference.hpp"

namespace e2egs::reference {

enum class LogMode { kLinLog, kLog };

constexpr double kLogEpsilon = 1e-3;
constexpr double kLinLogKnee = 20.0;  // on the 0..255 scale
constexpr int kSsimRadius = 5;        // 11 x 11 window
constexpr double kSsimSigma = 1.5;
constexpr double kSsimC1 = 0.01 * 0.01;
constexpr double kSsimC2 = 0.03 * 0.03;

double log_intensity(double intensity, LogMode mode);
double log_intensity_derivative(double intensity, LogMode mode);  // one-sided (x >= 20 branch) at the knee

// E_hat = L(I1) - L(I0), pixelwise.
Image synthesize_events(const Image& intensity0, const Image& intensity1, LogMode mode);

struct EventGradients {
  Image intensity0, intensity1;  // dL/dI0, dL/dI1
};
EventGradients synthesize_events_backward(const Image& intensity0, const Image& intensity1, LogMode mode,
                                          const Image& dL_devents);

// The normalised 11-tap Gaussian (the 2D window is its outer product).
Eigen::Matrix<double, 2 * kSsimRadius + 1, 1> ssim_window();
// Separable 11 x 11 blur with zero padding, output the input's size.
Image blur(const Image& image);
// Per-pixel SSIM between a and b.
Image ssim_map(const Image& a, const Image& b);

struct LossResult {
  double total = 0, edge = 0, dssim = 0;
  double pixels = 0;  // |Omega|
  Image d_total, d_edge, d_dssim;  // d(term)/dE_hat for each term separately (not lambda-weighted)
};

// `mask` may be empty (every pixel counts).
LossResult event_loss(const Image& events_hat, const Image& events, const Image& edges, const Image& mask,
                      double beta, double lambda, double blur_share = 0.0);

}  // namespace e2egs::reference
