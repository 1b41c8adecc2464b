// Densification statistics and the opacity reset against the CPU oracle.

#include "host/gpu/gaussian_optimizer.hpp"
#include "tests/gpu_test.hpp"
#include "tests/optim/optim_fixtures.hpp"
#include "tests/reference/optim_reference.hpp"

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

class DensificationStatsTest : public GpuTest {};

TEST_F(DensificationStatsTest, AccumulatesVisibleGradientNormsCountsAndMaxRadius) {
  std::mt19937 rng(21);
  const uint32_t n = 2000;
  host::GaussianModel model(context(), n + 10);
  model.upload(random_gaussians(rng, n));
  host::DensityStats stats(pipelines());
  const host::ScreenGradientScale scale = host::ScreenGradientScale::ndc(64, 48);
  engine::Buffer projected_buffer = engine::device_buffer<shared::ProjectedGaussian>(context(), n, "test projected");
  engine::Buffer gradient_buffer = engine::device_buffer<float>(context(), 2 * n, "test mean2d gradient");

  std::vector<shared::GaussianStats> expected(n, shared::GaussianStats{});
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::uniform_int_distribution<uint32_t> radius(1, 60);
  for (int render = 0; render < 4; ++render) {
    std::vector<shared::ProjectedGaussian> projected(n, shared::ProjectedGaussian{});
    std::vector<float> gradient(2 * n);
    for (uint32_t i = 0; i < n; ++i) {
      projected[i].radius = u(rng) < 0.3f ? 0u : radius(rng);
      projected[i].mean_x = float(i);  // the kernel must read only the radius
      gradient[2 * i] = 1e-5f * normal(rng);
      gradient[2 * i + 1] = 1e-5f * normal(rng);
      if (i % 97 == uint32_t(render)) gradient[2 * i + (i & 1)] = std::numeric_limits<float>::quiet_NaN();
    }
    engine::upload(context(), projected_buffer, projected);
    engine::upload(context(), gradient_buffer, gradient);
    engine::CommandBatch batch(context());
    stats.record(batch, model, projected_buffer, gradient_buffer, scale);
    batch.submit_and_wait();
    reference::accumulate_stats(expected, projected, gradient, scale);
  }
  const auto got = model.download_stats();
  size_t visible = 0;
  for (uint32_t i = 0; i < n; ++i) {
    EXPECT_EQ(got[i].visible_count, expected[i].visible_count) << i;
    EXPECT_EQ(got[i].max_radius, expected[i].max_radius) << i;
    // Float32 sums of four float32 norms against double: 1e-6 relative.
    EXPECT_NEAR(got[i].gradient_norm_sum, expected[i].gradient_norm_sum, 1e-6 * expected[i].gradient_norm_sum) << i;
    visible += expected[i].visible_count > 0;
  }
  EXPECT_GT(visible, n / 2);

  engine::CommandBatch batch(context());
  stats.record_reset(batch, model);
  batch.submit_and_wait();
  for (const auto& s : model.download_stats()) ASSERT_TRUE(s.gradient_norm_sum == 0 && s.visible_count == 0 && s.max_radius == 0);
}

TEST_F(DensificationStatsTest, RejectsBuffersTooSmallForTheModel) {
  std::mt19937 rng(22);
  host::GaussianModel model(context(), 100);
  model.upload(random_gaussians(rng, 100));
  host::DensityStats stats(pipelines());
  engine::Buffer projected = engine::device_buffer<shared::ProjectedGaussian>(context(), 100, "projected");
  engine::Buffer short_gradient = engine::device_buffer<float>(context(), 150, "short gradient");
  engine::CommandBatch batch(context());
  EXPECT_THROW(stats.record(batch, model, projected, short_gradient, {}), engine::EngineError);
}

TEST_F(DensificationStatsTest, OpacityResetClampsOpacityAndZeroesOnlyItsMoments) {
  std::mt19937 rng(23);
  const uint32_t n = 900;
  const auto params = random_gaussians(rng, n);
  const auto first = random_gradients(rng, n), second = random_gradients(rng, n);
  host::GaussianModel model(context(), n);
  model.upload(params);
  model.upload_moments(first, second);
  host::OpacityReset reset(pipelines());
  engine::CommandBatch batch(context());
  reset.record(batch, model, 0.01f);
  batch.submit_and_wait();
  const float limit = float(std::log(double(0.01f) / (1.0 - double(0.01f))));
  const auto p = model.download(), m = model.download_first_moments(), v = model.download_second_moments();
  size_t clamped = 0;
  for (uint32_t i = 0; i < n; ++i) {
    shared::GaussianParams want = params[i], want_m = first[i], want_v = second[i];
    want.opacity_logit = std::min(params[i].opacity_logit, limit);
    clamped += params[i].opacity_logit > limit;
    want_m.opacity_logit = 0;
    want_v.opacity_logit = 0;
    EXPECT_TRUE(bit_equal(p[i], want)) << i;
    EXPECT_TRUE(bit_equal(m[i], want_m)) << i;
    EXPECT_TRUE(bit_equal(v[i], want_v)) << i;
  }
  EXPECT_GT(clamped, n / 2);
  EXPECT_LT(clamped, n);
  EXPECT_THROW(reset.record(batch, model, 1.0f), engine::EngineError);
}

}  // namespace
}  // namespace e2egs::testing
