// The GPU event synthesis and E2EGS loss (host/gpu/event_loss.hpp), forward and backward, against
// the double-precision oracle tests/reference/loss_reference.hpp, under the validation layer and
// with every output buffer pre-filled with garbage.
//
// Tolerances (float kernels against double):
//   E_hat: absolute 1e-5; |L| <= ln 255 ~ 5.5 and float log is good to a few ulps of that.
//   mask, |Omega|: exact.
//   L_edge, L_dssim, total: relative 1e-4 (float blurs and variances s_bb - mu_b^2, float tile sums
//     of up to 10^5 terms).
//   dL/dI0, dL/dI1: absolute 1e-4 of the largest reference gradient magnitude of that plane.

#include "tests/loss/loss_fixture.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>

namespace e2egs::testing {
namespace {

using host::EventLossSettings;
using host::IntensityTransform;

constexpr double kEventsHatTolerance = 1e-5;
constexpr double kLossRelativeTolerance = 1e-4;
constexpr double kGradientRelativeTolerance = 1e-4;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool is_garbage(float v) { return std::bit_cast<uint32_t>(v) == kGarbage; }
bool is_garbage(const shared::LossResult& r) {
  return std::bit_cast<uint32_t>(r.total) == kGarbage && std::bit_cast<uint32_t>(r.edge) == kGarbage &&
         std::bit_cast<uint32_t>(r.dssim) == kGarbage && r.pixels == kGarbage;
}

void expect_loss_near(double gpu, double ref, const char* name) {
  if (std::isnan(ref)) {
    EXPECT_TRUE(std::isnan(gpu)) << name << ": GPU " << gpu << ", reference NaN";
    return;
  }
  EXPECT_NEAR(gpu, ref, kLossRelativeTolerance * std::fabs(ref) + 1e-12) << name;
}

void expect_gradient_near(const std::vector<float>& gpu, const reference::Image& ref, const char* name) {
  double peak = 0;
  for (Eigen::Index i = 0; i < ref.size(); ++i)
    if (std::isfinite(ref.data()[i])) peak = std::max(peak, std::fabs(ref.data()[i]));
  const PlaneError e = plane_error(gpu, ref);
  EXPECT_EQ(e.mismatches, 0u) << name << ": pixels where only one side is NaN or infinite";
  EXPECT_LE(e.max_abs, kGradientRelativeTolerance * peak)
      << name << ": worst pixel " << e.worst % ref.cols() << ", " << e.worst / ref.cols() << " (GPU "
      << gpu[e.worst] << ", reference " << ref.data()[e.worst] << ", peak " << peak
      << ")";
}

// Everything the GPU produced against the oracle, plus the untouched garbage around the outputs.
void expect_matches_reference(const LossPlanes& planes, const EventLossSettings& s, float weight, const LossRun& run) {
  const LossExpected ref = expected_event_loss(planes, s, weight);
  const PlaneError events = plane_error(run.events_hat, ref.events_hat);
  EXPECT_EQ(events.mismatches, 0u);
  EXPECT_LE(events.max_abs, kEventsHatTolerance) << "E_hat, pixel " << events.worst;
  for (size_t i = 0; i < planes.pixels(); ++i)
    ASSERT_EQ(run.mask[i], ref.mask.data()[i]) << "mask pixel " << i;

  const shared::LossResult& r = run.results[LossRun::kSlot];
  EXPECT_EQ(double(r.pixels), ref.loss.pixels);
  expect_loss_near(r.edge, ref.loss.edge, "L_edge");
  expect_loss_near(r.dssim, ref.loss.dssim, "L_dssim");
  expect_loss_near(r.total, ref.loss.total, "total");
  EXPECT_TRUE(is_garbage(run.before_results)) << "the result before the results range was written";
  for (uint32_t slot = 0; slot < LossRun::kSlots; ++slot)
    if (slot != LossRun::kSlot) {
      EXPECT_TRUE(is_garbage(run.results[slot])) << "result slot " << slot << " written";
    }

  expect_gradient_near(run.grad0, ref.grad0, "dL/dI0");
  expect_gradient_near(run.grad1, ref.grad1, "dL/dI1");
  const size_t n = planes.pixels();
  for (size_t i = 0; i < run.gradients.size(); ++i) {
    const bool inside = (i >= LossRun::kHead && i < LossRun::kHead + n) ||
                        (i >= LossRun::kHead + n + LossRun::kGap && i < LossRun::kHead + 2 * n + LossRun::kGap);
    if (!inside) {
      ASSERT_TRUE(is_garbage(run.gradients[i])) << "gradient buffer float " << i << " outside the planes";
    }
  }
}

struct LossCase {
  std::string name;
  uint32_t width, height, seed;
  IntensityTransform transform;
  float beta, lambda;
  uint32_t border;
  float alpha_threshold;
  float blur_share;
};

void PrintTo(const LossCase& c, std::ostream* os) { *os << c.name; }

class EventLossGpu : public GpuTest {
 protected:
  LossRun run(const LossPlanes& p, const EventLossSettings& s, float weight, const LossRunOptions& o = {}) {
    return run_event_loss(context(), pipelines(), p, s, weight, o);
  }
};

class EventLossGpuCases : public EventLossGpu, public ::testing::WithParamInterface<LossCase> {};

TEST_P(EventLossGpuCases, MatchesReference) {
  const LossCase& c = GetParam();
  const LossPlanes planes = random_loss_planes(c.width, c.height, c.seed, c.transform);
  EventLossSettings s;
  s.transform = c.transform;
  s.beta = c.beta;
  s.lambda = c.lambda;
  s.border = c.border;
  s.alpha_threshold = c.alpha_threshold;
  s.blur_share = c.blur_share;
  const float weight = 0.25f;
  const LossRun gpu = run(planes, s, weight);
  expect_matches_reference(planes, s, weight, gpu);
  // Guards against vacuous agreement: some pixels count, and the losses are not trivial.
  EXPECT_GT(gpu.results[LossRun::kSlot].pixels, 0u);
  EXPECT_GT(gpu.results[LossRun::kSlot].edge, 0.0f);
  EXPECT_GT(gpu.results[LossRun::kSlot].dssim, 0.0f);
}

INSTANTIATE_TEST_SUITE_P(
    EventLossGpuInputs, EventLossGpuCases,
    ::testing::Values(
        LossCase{"13x9_linlog_beta0_lambda0", 13, 9, 1, IntensityTransform::LinLog, 0.0f, 0.0f, 0, 0.0f, 0.0f},
        LossCase{"13x9_log_beta1_lambda1_border2", 13, 9, 2, IntensityTransform::Log, 1.0f, 1.0f, 2, 0.0f, 0.0f},
        LossCase{"1x1_linlog", 1, 1, 3, IntensityTransform::LinLog, 0.5f, 0.5f, 0, 0.0f, 0.0f},
        LossCase{"31x1_log_alpha", 31, 1, 4, IntensityTransform::Log, 0.5f, 0.5f, 0, 0.2f, 0.0f},
        LossCase{"17x33_linlog_beta1_lambda0_border3", 17, 33, 5, IntensityTransform::LinLog, 1.0f, 0.0f, 3, 0.0f, 0.0f},
        LossCase{"64x48_linlog_beta05_lambda05_alpha", 64, 48, 6, IntensityTransform::LinLog, 0.5f, 0.5f, 0, 0.3f, 0.0f},
        LossCase{"64x48_log_beta1_lambda05_border_alpha", 64, 48, 7, IntensityTransform::Log, 1.0f, 0.5f, 3, 0.2f, 0.0f},
        LossCase{"64x48_linlog_beta0_lambda1", 64, 48, 8, IntensityTransform::LinLog, 0.0f, 1.0f, 0, 0.0f, 0.0f},
        LossCase{"346x260_linlog_beta05_lambda02_border_alpha", 346, 260, 9, IntensityTransform::LinLog, 0.5f, 0.2f,
                 4, 0.1f, 0.0f},
        LossCase{"346x260_log_beta0_lambda1", 346, 260, 10, IntensityTransform::Log, 0.0f, 1.0f, 0, 0.0f, 0.0f},
        LossCase{"346x260_linlog_beta1_lambda0_seed11", 346, 260, 11, IntensityTransform::LinLog, 1.0f, 0.0f, 1,
                 0.0f, 0.0f},
        LossCase{"13x9_linlog_beta1_lambda0_blur1", 13, 9, 12, IntensityTransform::LinLog, 1.0f, 0.0f, 0, 0.0f, 1.0f},
        LossCase{"64x48_log_beta05_lambda05_border_alpha_blur05", 64, 48, 13, IntensityTransform::Log, 0.5f, 0.5f, 3,
                 0.2f, 0.5f},
        LossCase{"346x260_linlog_beta1_lambda03_border_alpha_blur07", 346, 260, 14, IntensityTransform::LinLog, 1.0f,
                 0.3f, 20, 0.8f, 0.7f}),
    [](const ::testing::TestParamInfo<LossCase>& param_info) { return param_info.param.name; });

// Intensities on both sides of the knee: the float branch decision must equal the exact one, or
// L' jumps from 255 ln(20) / 20 ~ 38.2 to 1 / I ~ 12.75.
TEST_F(EventLossGpu, LinLogBranchMatchesAtTheKnee) {
  LossPlanes p = random_loss_planes(40, 24, 21, IntensityTransform::LinLog);
  const float knee = linlog_knee_float();
  ASSERT_GE(255.0 * double(knee), 20.0);
  ASSERT_LT(255.0 * double(std::nextafter(knee, 0.0f)), 20.0);
  const float near[] = {knee, std::nextafter(knee, 0.0f), std::nextafter(knee, 1.0f),
                        std::nextafter(std::nextafter(knee, 0.0f), 0.0f), 20.0f / 255.0f, 0.0f};
  for (size_t i = 0; i < p.pixels(); ++i) {
    p.intensity0[i] = near[i % 6];
    p.intensity1[i] = near[(i / 6 + i) % 6];
  }
  EventLossSettings s;
  s.lambda = 0.5f;
  const LossRun gpu = run(p, s, 1.0f);
  expect_matches_reference(p, s, 1.0f, gpu);
  // Every pixel has a gradient in both planes; compare each one's branch through its ratio.
  const LossExpected ref = expected_event_loss(p, s, 1.0f);
  for (size_t i = 0; i < p.pixels(); ++i) {
    const double r = ref.grad1.data()[i];
    if (std::fabs(r) > 1e-2 * ref.grad1.abs().maxCoeff()) {
      ASSERT_NEAR(gpu.grad1[i] / r, 1.0, 1e-3) << "pixel " << i << ", I1 = " << p.intensity1[i];
    }
  }
}

TEST_F(EventLossGpu, EmptyMaskGivesZeroLossAndGradients) {
  const LossPlanes p = random_loss_planes(23, 19, 22, IntensityTransform::LinLog);
  EventLossSettings by_border;
  by_border.border = 10;  // 2 * 10 > 19 rows
  EventLossSettings huge_border;
  huge_border.border = UINT32_MAX;
  EventLossSettings by_alpha;
  by_alpha.alpha_threshold = 1.0f;  // no alpha exceeds 1
  for (const EventLossSettings& s : {by_border, huge_border, by_alpha}) {
    const LossRun gpu = run(p, s, 0.5f);
    const shared::LossResult& r = gpu.results[LossRun::kSlot];
    EXPECT_EQ(r.pixels, 0u);
    EXPECT_EQ(r.total, 0.0f);
    EXPECT_EQ(r.edge, 0.0f);
    EXPECT_EQ(r.dssim, 0.0f);
    for (size_t i = 0; i < p.pixels(); ++i) {
      ASSERT_EQ(gpu.mask[i], 0.0f);
      ASSERT_EQ(gpu.grad0[i], 0.0f) << i;
      ASSERT_EQ(gpu.grad1[i], 0.0f) << i;
    }
    const LossExpected ref = expected_event_loss(p, s, 0.5f);
    EXPECT_EQ(ref.loss.pixels, 0.0);
  }
}

// The oracle's documented behaviour: a NaN at a masked pixel stays out of L_edge (and out of
// |Omega|) but reaches SSIM, and its gradients, within 5 px.
TEST_F(EventLossGpu, NaNAtMaskedPixelsKeepsTheEdgeTermFinite) {
  LossPlanes p = random_loss_planes(48, 40, 23, IntensityTransform::LinLog);
  EventLossSettings s;
  s.border = 3;
  s.lambda = 0.4f;
  p.intensity0[1 * 48 + 20] = kNaN;      // masked by the border, 2 px from counted pixels
  p.events[39 * 48 + 10] = kNaN;         // bottom row
  p.edges[5 * 48 + 0] = kNaN;            // left column; M only enters the L2 term
  p.intensity1[2 * 48 + 46] = std::numeric_limits<float>::infinity();
  const LossRun gpu = run(p, s, 1.0f);
  const shared::LossResult& r = gpu.results[LossRun::kSlot];
  EXPECT_TRUE(std::isfinite(r.edge));
  EXPECT_TRUE(std::isnan(r.dssim));
  expect_matches_reference(p, s, 1.0f, gpu);

  // A NaN more than 5 px from every counted pixel leaves both losses finite; its gradients are
  // still NaN within 10 px of it (its neighbours' SSIM partials are 0 * NaN), on both sides.
  LossPlanes far = random_loss_planes(48, 40, 24, IntensityTransform::LinLog);
  far.intensity0[0] = kNaN;
  far.events[39 * 48 + 47] = kNaN;
  EventLossSettings wide;
  wide.border = 12;
  wide.lambda = 0.3f;
  const LossRun clean = run(far, wide, 1.0f);
  const shared::LossResult& c = clean.results[LossRun::kSlot];
  EXPECT_TRUE(std::isfinite(c.edge));
  EXPECT_TRUE(std::isfinite(c.dssim));
  expect_matches_reference(far, wide, 1.0f, clean);
}

TEST_F(EventLossGpu, BetaZeroReadsNoEdgeMapAndNoAlphaWithoutThreshold) {
  LossPlanes p = random_loss_planes(29, 21, 25, IntensityTransform::Log);
  std::fill(p.edges.begin(), p.edges.end(), kNaN);  // would poison every pixel if read
  std::fill(p.alpha0.begin(), p.alpha0.end(), kNaN);
  EventLossSettings s;
  s.transform = IntensityTransform::Log;
  s.beta = 0.0f;
  s.lambda = 0.3f;
  const LossRun bound = run(p, s, 2.0f);
  expect_matches_reference(p, s, 2.0f, bound);
  EXPECT_TRUE(std::isfinite(bound.results[LossRun::kSlot].total));
  const LossRun unbound = run(p, s, 2.0f, {.bind_alpha = false, .bind_edges = false});
  expect_matches_reference(p, s, 2.0f, unbound);
}

TEST_F(EventLossGpu, ForwardOnlyWritesNoGradients) {
  const LossPlanes p = random_loss_planes(35, 26, 26, IntensityTransform::LinLog);
  EventLossSettings s;
  s.border = 2;
  const LossRun with = run(p, s, 1.0f);
  const LossRun without = run(p, s, 1.0f, {.gradients = false});
  EXPECT_EQ(std::bit_cast<uint32_t>(with.results[LossRun::kSlot].total),
            std::bit_cast<uint32_t>(without.results[LossRun::kSlot].total));
  EXPECT_TRUE(std::all_of(without.gradients.begin(), without.gradients.end(), [](float v) { return is_garbage(v); }));
}

TEST_F(EventLossGpu, SameInputsGiveBitIdenticalResults) {
  const LossPlanes p = random_loss_planes(346, 260, 27, IntensityTransform::LinLog);
  EventLossSettings s;
  s.border = 2;
  s.alpha_threshold = 0.05f;
  s.lambda = 0.5f;
  const LossRun a = run(p, s, 0.5f), b = run(p, s, 0.5f);
  const shared::LossResult &ra = a.results[LossRun::kSlot], &rb = b.results[LossRun::kSlot];
  EXPECT_EQ(std::bit_cast<uint32_t>(ra.total), std::bit_cast<uint32_t>(rb.total));
  EXPECT_EQ(std::bit_cast<uint32_t>(ra.edge), std::bit_cast<uint32_t>(rb.edge));
  EXPECT_EQ(std::bit_cast<uint32_t>(ra.dssim), std::bit_cast<uint32_t>(rb.dssim));
  EXPECT_EQ(ra.pixels, rb.pixels);
  for (size_t i = 0; i < a.gradients.size(); ++i)
    ASSERT_EQ(std::bit_cast<uint32_t>(a.gradients[i]), std::bit_cast<uint32_t>(b.gradients[i])) << i;
}

// Two windows in one submit share the scratch; each result and gradient pair matches its own
// oracle, and the results sit in their slots.
TEST_F(EventLossGpu, SeveralWindowsInOneSubmit) {
  const uint32_t w = 50, h = 37;
  const LossPlanes first = random_loss_planes(w, h, 28, IntensityTransform::LinLog);
  const LossPlanes second = random_loss_planes(w, h, 29, IntensityTransform::LinLog);
  const size_t n = first.pixels();
  auto upload = [&](const std::vector<float>& v) {
    engine::Buffer b = engine::device_buffer<float>(context(), n, "test plane");
    engine::upload(context(), b, v);
    return b;
  };
  std::vector<engine::Buffer> keep;
  host::EventLossInputs inputs[2];
  for (int k = 0; k < 2; ++k) {
    const LossPlanes& p = k == 0 ? first : second;
    for (const std::vector<float>* v : {&p.intensity0, &p.intensity1, &p.alpha0, &p.alpha1, &p.events, &p.edges})
      keep.push_back(upload(*v));
    const size_t base = keep.size() - 6;
    inputs[k] = {keep[base], keep[base + 1], keep[base + 2], keep[base + 3], keep[base + 4], keep[base + 5]};
  }
  engine::Buffer results = engine::device_buffer<shared::LossResult>(context(), 2, "test results");
  engine::Buffer grads = engine::device_buffer<float>(context(), 4 * n, "test gradients");
  fill_garbage(context(), results);
  fill_garbage(context(), grads);
  EventLossSettings s;
  s.alpha_threshold = 0.1f;
  s.lambda = 0.5f;
  host::EventLoss loss(context(), pipelines(), w, h);
  engine::CommandBatch batch(context());
  const VkDeviceSize plane = n * 4;
  for (uint32_t k = 0; k < 2; ++k)
    loss.record(batch, inputs[k],
                {engine::BufferRange(results), engine::BufferRange(grads, 2 * k * plane, plane),
                 engine::BufferRange(grads, (2 * k + 1) * plane, plane)},
                s, k, 0.5f);
  batch.submit_and_wait();
  const std::vector<shared::LossResult> r = host::download_loss_results(context(), results, 2);
  const std::vector<float> g = engine::download<float>(context(), grads, 4 * n);
  for (uint32_t k = 0; k < 2; ++k) {
    const LossExpected ref = expected_event_loss(k == 0 ? first : second, s, 0.5f);
    EXPECT_EQ(double(r[k].pixels), ref.loss.pixels);
    expect_loss_near(r[k].total, ref.loss.total, "total");
    expect_gradient_near({g.begin() + 2 * k * n, g.begin() + (2 * k + 1) * n}, ref.grad0, "dL/dI0");
    expect_gradient_near({g.begin() + (2 * k + 1) * n, g.begin() + (2 * k + 2) * n}, ref.grad1, "dL/dI1");
  }
  EXPECT_NE(r[0].total, r[1].total);
}

TEST_F(EventLossGpu, RejectsBadInputs) {
  const uint32_t w = 20, h = 10;
  const VkDeviceSize plane = w * h * 4;
  engine::Buffer a = engine::device_buffer<float>(context(), 8 * w * h, "test inputs");
  engine::Buffer results = engine::device_buffer<shared::LossResult>(context(), 2, "test results");
  host::EventLoss loss(context(), pipelines(), w, h);
  auto at = [&](uint32_t k) { return engine::BufferRange(a, k * plane, plane); };
  const host::EventLossInputs good{at(0), at(1), at(2), at(3), at(4), at(5)};
  const host::EventLossOutputs good_out{engine::BufferRange(results), at(6), at(7)};
  const EventLossSettings s;
  auto rejects = [&](host::EventLossInputs in, host::EventLossOutputs out, EventLossSettings settings, uint32_t slot,
                     float weight, const char* what) {
    engine::CommandBatch batch(context());
    EXPECT_THROW(loss.record(batch, in, out, settings, slot, weight), std::invalid_argument) << what;
  };
  {
    engine::CommandBatch batch(context());
    EXPECT_NO_THROW(loss.record(batch, good, good_out, s, 1, 1.0f));
  }
  host::EventLossInputs in = good;
  in.intensity0 = {};
  rejects(in, good_out, s, 0, 1.0f, "missing I0");
  in = good;
  in.events = engine::BufferRange(a, 4 * plane, plane - 4);
  rejects(in, good_out, s, 0, 1.0f, "short E");
  in = good;
  in.intensity1 = engine::BufferRange(a, plane + 2, plane);
  rejects(in, good_out, s, 0, 1.0f, "misaligned I1");
  in = good;
  in.edges = {};
  rejects(in, good_out, s, 0, 1.0f, "no M with beta != 0");
  EventLossSettings alpha = s;
  alpha.alpha_threshold = 0.5f;
  in = good;
  in.alpha1 = {};
  rejects(in, good_out, alpha, 0, 1.0f, "no alpha with a threshold");
  host::EventLossOutputs out = good_out;
  rejects(good, out, s, 2, 1.0f, "slot beyond the results");
  out.results = engine::BufferRange(results, 4, 16);
  rejects(good, out, s, 0, 1.0f, "results not 16-byte aligned");
  out = good_out;
  out.grad_intensity0 = at(0);
  rejects(good, out, s, 0, 1.0f, "dL/dI0 over I0");
  out = good_out;
  out.grad_intensity1 = out.grad_intensity0;
  rejects(good, out, s, 0, 1.0f, "both gradients in one place");
  out = good_out;
  out.grad_intensity1 = {};
  rejects(good, out, s, 0, 1.0f, "only one gradient");
  EventLossSettings bad = s;
  bad.lambda = kNaN;
  rejects(good, good_out, bad, 0, 1.0f, "NaN lambda");
  bad = s;
  bad.blur_share = kNaN;
  rejects(good, good_out, bad, 0, 1.0f, "NaN blur_share");
  rejects(good, good_out, s, 0, std::numeric_limits<float>::infinity(), "infinite weight");
  EXPECT_THROW(host::EventLoss(context(), pipelines(), 0, 5), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
