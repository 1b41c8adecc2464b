// Event synthesis and the E2EGS loss: closed forms, masking, and central finite differences of
// every term (tolerances in reference_fixtures.hpp unless stated).
#include "tests/reference/loss_reference.hpp"
#include "tests/reference/reference_fixtures.hpp"

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

using reference::Image;
using reference::LogMode;

Image random_image(std::mt19937& rng, int h, int w, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Image::NullaryExpr(h, w, [&] { return u(rng); });
}

Image random_mask(std::mt19937& rng, int h, int w) {
  std::bernoulli_distribution keep(0.7);
  return Image::NullaryExpr(h, w, [&] { return keep(rng) ? 1.0 : 0.0; });
}

TEST(LossReference, SsimWindowIsANormalisedSymmetricGaussian) {
  const auto w = reference::ssim_window();
  EXPECT_NEAR(w.sum(), 1.0, 1e-15);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(w[k], w[10 - k]);
  EXPECT_NEAR(w[6] / w[5], std::exp(-1.0 / (2.0 * 1.5 * 1.5)), 1e-15);
}

// Zero padding: a constant image keeps its value only where the whole window fits, and the
// blur is its own adjoint (what the SSIM backward relies on).
TEST(LossReference, BlurIsZeroPaddedAndSelfAdjoint) {
  const Image ones = Image::Ones(14, 13);
  const Image b = reference::blur(ones);
  EXPECT_NEAR(b(6, 6), 1.0, 1e-15);
  EXPECT_LT(b(0, 0), 0.5);
  const auto w = reference::ssim_window();
  EXPECT_NEAR(b(0, 6), w.tail<6>().sum(), 1e-15);  // rows above the image are zero
  std::mt19937 rng(31);
  const Image x = random_image(rng, 9, 12, -1.0, 1.0), y = random_image(rng, 9, 12, -1.0, 1.0);
  EXPECT_NEAR((reference::blur(x) * y).sum(), (x * reference::blur(y)).sum(), 1e-13);
}

TEST(LossReference, SsimOfAnImageWithItselfIsOne) {
  std::mt19937 rng(32);
  const Image e = random_image(rng, 10, 12, -0.5, 0.5);
  EXPECT_LT((reference::ssim_map(e, e) - 1.0).abs().maxCoeff(), 1e-12);
  const auto r = reference::event_loss(e, e, random_image(rng, 10, 12, 0.0, 1.0), Image(), 3.0, 0.4);
  EXPECT_NEAR(r.dssim, 0.0, 1e-12);
  EXPECT_EQ(r.edge, 0.0);
  // A minimum: the gradient vanishes there.
  EXPECT_LT(r.d_total.abs().maxCoeff(), 1e-12);
  // And SSIM falls below one for a different image.
  EXPECT_LT(reference::ssim_map(e, 0.5 * e).mean(), 0.999);
}

TEST(LossReference, EdgeTermIsTheMeanSquaredErrorWhenBetaIsZero) {
  std::mt19937 rng(33);
  const Image e = random_image(rng, 10, 12, -0.5, 0.5), e_hat = random_image(rng, 10, 12, -0.5, 0.5);
  const Image edges = random_image(rng, 10, 12, 0.0, 1.0);
  const auto r = reference::event_loss(e_hat, e, edges, Image(), 0.0, 0.0);
  EXPECT_NEAR(r.edge, (e_hat - e).square().mean(), 1e-15);
  EXPECT_EQ(r.total, r.edge);
  EXPECT_EQ(r.pixels, 120.0);
  // beta weights edge pixels: (1 + beta M).
  const auto weighted = reference::event_loss(e_hat, e, edges, Image(), 2.0, 0.0);
  EXPECT_NEAR(weighted.edge, ((1.0 + 2.0 * edges) * (e_hat - e).square()).mean(), 1e-15);
  // lambda = 1 is D-SSIM alone.
  const auto dssim = reference::event_loss(e_hat, e, edges, Image(), 2.0, 1.0);
  EXPECT_EQ(dssim.total, dssim.dssim);
  EXPECT_NEAR(dssim.dssim, 1.0 - reference::ssim_map(e, e_hat).mean(), 1e-15);
}

// The blurred share compares G*E_hat with G*E: a difference that is constant near a counted pixel
// counts kappa times over, a one-pixel line (E_hat - E = c on a column, far from the image's
// sides) about c^2 as in the sharp term, and a difference the blur averages away counts almost
// nothing.
TEST(LossReference, BlurredShareComparesTheBlurredMaps) {
  const int H = 40, W = 40;
  const double kappa = 1.0 / reference::ssim_window().squaredNorm();
  Image centre = Image::Zero(H, W);
  centre(20, 20) = 1.0;  // only this pixel counts
  const Image e = Image::Zero(H, W), no_edges = Image::Zero(H, W);
  const auto constant = reference::event_loss(Image::Constant(H, W, 0.5), e, no_edges, centre, 0.0, 0.0, 1.0);
  EXPECT_NEAR(constant.edge, kappa * 0.25, 1e-12);
  Image line = Image::Zero(H, W);
  line.col(20).setConstant(0.5);
  const auto on_line = reference::event_loss(line, e, no_edges, centre, 0.0, 0.0, 1.0);
  Image row = Image::Zero(H, W);
  row.row(20).setOnes();  // every pixel of row 20 counts: the line's energy across it
  const auto across = reference::event_loss(line, e, no_edges, row, 0.0, 0.0, 1.0);
  EXPECT_NEAR(across.edge * W, 0.25, 1e-9) << "a line's blurred L2, summed across it, is its sharp one";
  EXPECT_LT(on_line.edge, constant.edge);
  Image checker = Image::Zero(H, W);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) checker(j, i) = (i + j) % 2 == 0 ? 0.5 : -0.5;
  const auto fine = reference::event_loss(checker, e, no_edges, centre, 0.0, 0.0, 1.0);
  const auto sharp = reference::event_loss(checker, e, no_edges, centre, 0.0, 0.0, 0.0);
  EXPECT_NEAR(sharp.edge, 0.25, 1e-15);
  EXPECT_LT(fine.edge, 1e-3 * sharp.edge);
  // gamma mixes the two.
  const auto half = reference::event_loss(checker, e, no_edges, centre, 0.0, 0.0, 0.5);
  EXPECT_NEAR(half.edge, 0.5 * sharp.edge + 0.5 * fine.edge, 1e-15);
}

// Masked pixels drop out of both sums and of |Omega|; their values still enter the SSIM windows
// of unmasked neighbours, so only a pixel more than 5 px from every unmasked one is fully inert.
TEST(LossReference, MaskedPixelsContributeNothing) {
  std::mt19937 rng(34);
  const int H = 8, W = 20;
  const Image e = random_image(rng, H, W, -0.5, 0.5), edges = random_image(rng, H, W, 0.0, 1.0);
  Image e_hat = random_image(rng, H, W, -0.5, 0.5);
  Image mask = Image::Ones(H, W);
  mask.rightCols(W - 8) = 0.0;  // columns 8..19 ignored
  const auto r = reference::event_loss(e_hat, e, edges, mask, 1.5, 0.5);
  EXPECT_EQ(r.pixels, 8.0 * H);
  EXPECT_NEAR(r.edge, ((1.0 + 1.5 * edges) * (e_hat - e).square()).leftCols(8).sum() / (8.0 * H), 1e-15);
  EXPECT_NEAR(r.dssim, 1.0 - reference::ssim_map(e, e_hat).leftCols(8).sum() / (8.0 * H), 1e-15);
  EXPECT_TRUE((r.d_edge.rightCols(W - 8) == 0.0).all());
  EXPECT_TRUE((r.d_total.rightCols(W - 13) == 0.0).all());  // beyond the SSIM window's reach
  e_hat(3, 17) += 5.0;
  const auto changed = reference::event_loss(e_hat, e, edges, mask, 1.5, 0.5);
  EXPECT_EQ(changed.total, r.total);
  // Nothing unmasked: every term and gradient is zero.
  const auto none = reference::event_loss(e_hat, e, edges, Image::Zero(H, W), 1.5, 0.5);
  EXPECT_EQ(none.total, 0.0);
  EXPECT_TRUE((none.d_total == 0.0).all());
}

// Each term separately and combined, against central differences in E_hat.
TEST(LossReference, EveryTermMatchesFiniteDifferences) {
  for (int seed = 0; seed < 3; ++seed) {
    std::mt19937 rng(40 + seed);
    const int H = 10, W = 12;
    const Image e = random_image(rng, H, W, -0.6, 0.6), edges = random_image(rng, H, W, 0.0, 1.0);
    const Image mask = seed == 0 ? Image() : random_mask(rng, H, W);
    Image e_hat = random_image(rng, H, W, -0.6, 0.6);
    const double beta = 2.0, lambda = 0.3, blur_share = seed == 2 ? 0.6 : 0.0;
    const auto r = reference::event_loss(e_hat, e, edges, mask, beta, lambda, blur_share);
    for (int j = 0; j < H; ++j) {
      for (int i = 0; i < W; ++i) {
        const std::string at = "seed " + std::to_string(seed) + " pixel " + std::to_string(i) + "," + std::to_string(j);
        const auto term = [&](double reference::LossResult::*field) {
          return [&, field] { return reference::event_loss(e_hat, e, edges, mask, beta, lambda, blur_share).*field; };
        };
        expect_derivative(r.d_edge(j, i), central_difference(term(&reference::LossResult::edge), e_hat(j, i)), {},
                          at + " edge");
        expect_derivative(r.d_dssim(j, i), central_difference(term(&reference::LossResult::dssim), e_hat(j, i)), {},
                          at + " dssim");
        expect_derivative(r.d_total(j, i), central_difference(term(&reference::LossResult::total), e_hat(j, i)), {},
                          at + " total");
      }
    }
  }
}

TEST(LossReference, LinLogIsContinuousAtTwentyAndLogUsesItsEpsilon) {
  const double knee = 20.0 / 255.0;
  EXPECT_NEAR(reference::log_intensity(std::nextafter(knee, 0.0), LogMode::kLinLog), std::log(20.0), 1e-14);
  EXPECT_NEAR(reference::log_intensity(knee, LogMode::kLinLog), std::log(20.0), 1e-15);
  EXPECT_NEAR(reference::log_intensity(0.5, LogMode::kLinLog), std::log(127.5), 1e-15);
  EXPECT_NEAR(reference::log_intensity(0.01, LogMode::kLinLog), 2.55 * std::log(20.0) / 20.0, 1e-15);
  EXPECT_EQ(reference::log_intensity(0.0, LogMode::kLinLog), 0.0);
  EXPECT_NEAR(reference::log_intensity(0.0, LogMode::kLog), std::log(1e-3), 1e-15);
  EXPECT_NEAR(reference::log_intensity(0.3, LogMode::kLog), std::log(0.301), 1e-15);
}

// dL/dI0 and dL/dI1 through E_hat = L(I1) - L(I0), on both sides of the lin-log knee.
TEST(LossReference, EventSynthesisBackwardMatchesFiniteDifferences) {
  std::mt19937 rng(35);
  for (LogMode mode : {LogMode::kLinLog, LogMode::kLog}) {
    Image i0 = random_image(rng, 4, 5, 0.0, 0.6), i1 = random_image(rng, 4, 5, 0.0, 0.6);
    const Image upstream = random_image(rng, 4, 5, -1.0, 1.0);
    const auto g = reference::synthesize_events_backward(i0, i1, mode, upstream);
    const auto f = [&] { return (upstream * reference::synthesize_events(i0, i1, mode)).sum(); };
    for (int j = 0; j < 4; ++j) {
      for (int i = 0; i < 5; ++i) {
        expect_derivative(g.intensity0(j, i), central_difference(f, i0(j, i)), {}, "I0");
        expect_derivative(g.intensity1(j, i), central_difference(f, i1(j, i)), {}, "I1");
      }
    }
    // About a third of the draws fall below the knee at 20/255 = 0.078.
    EXPECT_GT((i0 < 20.0 / 255.0).count() + (i1 < 20.0 / 255.0).count(), 0);
  }
}

TEST(LossReference, NonFiniteInputsPropagateWithoutCrashing) {
  std::mt19937 rng(36);
  const Image e = random_image(rng, 10, 12, -0.5, 0.5), edges = random_image(rng, 10, 12, 0.0, 1.0);
  Image e_hat = random_image(rng, 10, 12, -0.5, 0.5);
  e_hat(4, 4) = std::numeric_limits<double>::quiet_NaN();
  const auto r = reference::event_loss(e_hat, e, edges, Image(), 1.0, 0.5);
  EXPECT_TRUE(std::isnan(r.total));
  EXPECT_TRUE(std::isnan(reference::log_intensity(-1.0, LogMode::kLog)));
}

}  // namespace
}  // namespace e2egs::testing
