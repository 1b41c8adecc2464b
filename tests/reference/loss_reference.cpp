#include "tests/reference/loss_reference.hpp"

#include <cmath>

namespace e2egs::reference {

double log_intensity(double intensity, LogMode mode) {
  if (mode == LogMode::kLog) return std::log(kLogEpsilon + intensity);
  const double x = 255.0 * intensity;
  return x < kLinLogKnee ? x * std::log(kLinLogKnee) / kLinLogKnee : std::log(x);
}

double log_intensity_derivative(double intensity, LogMode mode) {
  if (mode == LogMode::kLog) return 1.0 / (kLogEpsilon + intensity);
  const double x = 255.0 * intensity;
  return x < kLinLogKnee ? 255.0 * std::log(kLinLogKnee) / kLinLogKnee : 1.0 / intensity;  // d ln(255 I)/dI
}

Image synthesize_events(const Image& intensity0, const Image& intensity1, LogMode mode) {
  return intensity1.unaryExpr([mode](double v) { return log_intensity(v, mode); }) -
         intensity0.unaryExpr([mode](double v) { return log_intensity(v, mode); });
}

EventGradients synthesize_events_backward(const Image& intensity0, const Image& intensity1, LogMode mode,
                                          const Image& dL_devents) {
  EventGradients g;
  g.intensity1 = dL_devents * intensity1.unaryExpr([mode](double v) { return log_intensity_derivative(v, mode); });
  g.intensity0 = -dL_devents * intensity0.unaryExpr([mode](double v) { return log_intensity_derivative(v, mode); });
  return g;
}

Eigen::Matrix<double, 2 * kSsimRadius + 1, 1> ssim_window() {
  Eigen::Matrix<double, 2 * kSsimRadius + 1, 1> w;
  for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
    w[k + kSsimRadius] = std::exp(-(k * k) / (2.0 * kSsimSigma * kSsimSigma));
  }
  return w / w.sum();
}

Image blur(const Image& image) {
  const auto w = ssim_window();
  const int H = static_cast<int>(image.rows()), W = static_cast<int>(image.cols());
  Image rows_done = Image::Zero(H, W), out = Image::Zero(H, W);
  for (int j = 0; j < H; ++j) {
    for (int i = 0; i < W; ++i) {
      for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
        if (i + k >= 0 && i + k < W) rows_done(j, i) += w[k + kSsimRadius] * image(j, i + k);
      }
    }
  }
  for (int j = 0; j < H; ++j) {
    for (int i = 0; i < W; ++i) {
      for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
        if (j + k >= 0 && j + k < H) out(j, i) += w[k + kSsimRadius] * rows_done(j + k, i);
      }
    }
  }
  return out;
}

namespace {

// The five blurred statistics and the SSIM factors at every pixel.
struct SsimTerms {
  Image mu_a, mu_b, a1, a2, b1, b2, ssim;
};

SsimTerms ssim_terms(const Image& a, const Image& b) {
  SsimTerms t;
  t.mu_a = blur(a);
  t.mu_b = blur(b);
  const Image var_a = blur(a * a) - t.mu_a * t.mu_a;
  const Image var_b = blur(b * b) - t.mu_b * t.mu_b;
  const Image cov = blur(a * b) - t.mu_a * t.mu_b;
  t.a1 = 2.0 * t.mu_a * t.mu_b + kSsimC1;
  t.a2 = 2.0 * cov + kSsimC2;
  t.b1 = t.mu_a * t.mu_a + t.mu_b * t.mu_b + kSsimC1;
  t.b2 = var_a + var_b + kSsimC2;
  t.ssim = (t.a1 * t.a2) / (t.b1 * t.b2);
  return t;
}

}  // namespace

Image ssim_map(const Image& a, const Image& b) { return ssim_terms(a, b).ssim; }

LossResult event_loss(const Image& events_hat, const Image& events, const Image& edges, const Image& mask,
                      double beta, double lambda, double blur_share) {
  const Eigen::Index H = events_hat.rows(), W = events_hat.cols();
  const Image m = mask.size() == 0 ? Image::Ones(H, W) : mask;
  LossResult r;
  r.d_total.setZero(H, W);
  r.d_edge.setZero(H, W);
  r.d_dssim.setZero(H, W);
  r.pixels = m.sum();
  if (r.pixels == 0.0) return r;

  // select(), not a product with m: a NaN at a masked pixel must not reach the sums.
  const auto keep = m > 0.0;
  const Image diff = keep.select(events_hat - events, 0.0);
  const Image weight = keep.select(m * (1.0 + beta * edges), 0.0);
  r.edge = (weight * diff * diff).sum() / r.pixels;
  r.d_edge = 2.0 * weight * diff / r.pixels;
  if (blur_share > 0.0) {
    // gamma kappa w (G*(E_hat - E))^2: the blur is its own adjoint, so its gradient is
    // G*(2 gamma kappa w G*(E_hat - E)). Masked pixels still enter their neighbours' blurs.
    const double kappa = 1.0 / ssim_window().squaredNorm();
    const Image blurred_diff = keep.select(blur(events_hat - events), 0.0);
    r.edge = (1.0 - blur_share) * r.edge + blur_share * kappa * (weight * blurred_diff * blurred_diff).sum() / r.pixels;
    r.d_edge = (1.0 - blur_share) * r.d_edge + blur(2.0 * blur_share * kappa * weight * blurred_diff) / r.pixels;
  }

  // SSIM(E, E_hat) with a = E (fixed), b = E_hat. Holding the raw blurs s_bb = G*(b^2) and
  // s_ab = G*(ab) fixed, var_b = s_bb - mu_b^2 and cov = s_ab - mu_a mu_b give
  //   dS/dmu_b = (2 mu_a a2 - 2 mu_a a1) / (b1 b2) - S (2 mu_b / b1 - 2 mu_b / b2),
  //   dS/ds_bb = -S / b2,   dS/ds_ab = 2 a1 / (b1 b2);
  // then dL/db = G*(g dS/dmu_b) + 2 b G*(g dS/ds_bb) + a G*(g dS/ds_ab), g = dL/dS = -m / |Omega|.
  const SsimTerms t = ssim_terms(events, events_hat);
  r.dssim = 1.0 - keep.select(m * t.ssim, 0.0).sum() / r.pixels;
  const Image g = -m / r.pixels;
  const Image denominator = t.b1 * t.b2;
  const Image dS_dmu_b =
      (2.0 * t.mu_a * t.a2 - 2.0 * t.mu_a * t.a1) / denominator - t.ssim * (2.0 * t.mu_b / t.b1 - 2.0 * t.mu_b / t.b2);
  const Image dS_dsbb = -t.ssim / t.b2;
  const Image dS_dsab = 2.0 * t.a1 / denominator;
  r.d_dssim = blur(g * dS_dmu_b) + 2.0 * events_hat * blur(g * dS_dsbb) + events * blur(g * dS_dsab);

  r.total = (1.0 - lambda) * r.edge + lambda * r.dssim;
  r.d_total = (1.0 - lambda) * r.d_edge + lambda * r.d_dssim;
  return r;
}

}  // namespace e2egs::reference
