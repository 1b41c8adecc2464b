// Adam on the GPU against the double-precision oracle (tests/reference/optim_reference.hpp).

#include "host/gpu/gaussian_optimizer.hpp"
#include "tests/gpu_test.hpp"
#include "tests/optim/optim_fixtures.hpp"
#include "tests/reference/optim_reference.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

class AdamTest : public GpuTest {};

double group_rate(const host::AdamSettings& a, int k) {
  const double rates[5] = {a.lr_means, a.lr_log_scales, a.lr_rotation, a.lr_opacity, a.lr_f_dc};
  return rates[reference::parameter_group(k)];
}

// Float32 state against float64 over a few steps. Parameters: 1e-5 relative, with a floor of
// 1e-5 x the group's learning rate (each step moves a parameter by about lr, and a component
// whose gradients change sign has a first moment that cancels). First moments: 1e-5 relative,
// floor 1e-5 x the component's largest |gradient| so far (the same cancellation). Second moments
// are sums of squares: 1e-5 relative, floor 1e-5 x (1 - beta2) x that largest |gradient|^2 (the
// opacity decay's pull is added to the gradient in float, and where it cancels the loss's
// gradient the square of a small sum carries the sum's rounding).
struct Worst {
  double params = 0, first = 0, second = 0;
};

void compare(const reference::AdamState& expected, const std::vector<shared::GaussianParams>& params,
             const std::vector<shared::GaussianParams>& first, const std::vector<shared::GaussianParams>& second,
             const std::vector<reference::Params12>& max_abs_gradient, const host::AdamSettings& a, Worst& worst) {
  for (size_t i = 0; i < params.size(); ++i)
    for (int k = 0; k < 12; ++k) {
      const double p = floats(params[i])[k], m = floats(first[i])[k], v = floats(second[i])[k];
      const double ep = expected.params[i][k], em = expected.first[i][k], ev = expected.second[i][k];
      worst.params = std::max(worst.params, std::fabs(p - ep) / (std::fabs(ep) + group_rate(a, k)));
      worst.first = std::max(worst.first, std::fabs(m - em) / (std::fabs(em) + max_abs_gradient[i][k] + 1e-30));
      const double square_floor = (1.0 - a.beta2) * max_abs_gradient[i][k] * max_abs_gradient[i][k];
      worst.second = std::max(worst.second, std::fabs(v - ev) / (std::fabs(ev) + square_floor + 1e-30));
    }
}

// Eight steps of `settings` on the GPU and in the oracle, compared after each.
void expect_matches_reference(engine::Context& context, engine::PipelineCache& pipelines,
                              const host::AdamSettings& settings, uint32_t rng_seed) {
  std::mt19937 rng(rng_seed);
  const uint32_t n = 1500, capacity = 1600;
  const auto params = random_gaussians(rng, n);
  host::GaussianModel model(context, capacity);
  // The tail past count holds 1.0 in parameters and gradients: a kernel that ran past count
  // would move it.
  fill_garbage(context, model.params(), std::bit_cast<uint32_t>(1.0f));
  model.upload(params);
  fill_garbage(context, model.gradients(), std::bit_cast<uint32_t>(1.0f));
  host::Adam adam(pipelines);

  reference::AdamState expected = reference::adam_initial_state(params);
  std::vector<reference::Params12> max_abs_gradient(n, reference::Params12{});
  Worst worst;
  for (uint32_t step = 1; step <= 8; ++step) {
    const auto gradients = random_gradients(rng, n);
    for (uint32_t i = 0; i < n; ++i)
      for (int k = 0; k < 12; ++k)  // the decay's pull is at most decay / 4
        max_abs_gradient[i][k] = std::max(max_abs_gradient[i][k], std::fabs(floats(gradients[i])[k]) +
                                                                      (k == 10 ? 0.25 * settings.opacity_decay : 0.0));
    model.upload_gradients(gradients);
    engine::CommandBatch batch(context);
    adam.record(batch, model, settings, step);
    batch.submit_and_wait();
    reference::adam_step(expected, gradients, settings, step);
    compare(expected, model.download(), model.download_first_moments(), model.download_second_moments(),
            max_abs_gradient, settings, worst);
  }
  EXPECT_LE(worst.params, 1e-5);
  EXPECT_LE(worst.first, 1e-5);
  EXPECT_LE(worst.second, 1e-5);
  ::testing::Test::RecordProperty("worst_relative_error_params", fmt::format("{:.3g}", worst.params));
  ::testing::Test::RecordProperty("worst_relative_error_first_moments", fmt::format("{:.3g}", worst.first));
  ::testing::Test::RecordProperty("worst_relative_error_second_moments", fmt::format("{:.3g}", worst.second));

  const auto all = engine::download<shared::GaussianParams>(context, model.params(), capacity);
  for (uint32_t i = n; i < capacity; ++i)
    for (int k = 0; k < 12; ++k) ASSERT_EQ(floats(all[i])[k], 1.0f) << "Gaussian " << i << " past the count changed";
}

TEST_F(AdamTest, MatchesTheDoublePrecisionReferenceOverSeveralSteps) {
  expect_matches_reference(context(), pipelines(), host::AdamSettings::for_scene(2.5f), 11);
}

TEST_F(AdamTest, OpacityDecayMatchesTheReference) {
  host::AdamSettings settings = host::AdamSettings::for_scene(2.5f);
  settings.opacity_decay = 0.3f;
  expect_matches_reference(context(), pipelines(), settings, 14);
}

// Independent of the oracle: with no gradient from any loss the decay alone lowers every opacity
// logit by Adam's normalised step, the learning rate (exactly at the first step, where m / sqrt(v)
// is the gradient's sign; within a few percent after, as the pull changes with the opacity), and
// changes nothing else.
TEST_F(AdamTest, OpacityDecayAloneLowersEveryOpacityByTheLearningRate) {
  std::mt19937 rng(15);
  const uint32_t n = 300;
  host::GaussianModel model(context(), n);
  model.upload(random_gaussians(rng, n));  // gradients and moments are zero
  host::Adam adam(pipelines());
  host::AdamSettings settings;
  settings.opacity_decay = 1e-3f;
  for (uint32_t step = 1; step <= 3; ++step) {
    const auto before = model.download();
    engine::CommandBatch batch(context());
    adam.record(batch, model, settings, step);
    batch.submit_and_wait();
    const auto after = model.download();
    const double tolerance = step == 1 ? 1e-5 : 0.05 * settings.lr_opacity;
    for (uint32_t i = 0; i < n; ++i)
      for (int k = 0; k < 12; ++k) {
        const float was = floats(before[i])[k], now = floats(after[i])[k];
        if (k == 10)
          EXPECT_NEAR(was - now, settings.lr_opacity, tolerance) << "Gaussian " << i << ", step " << step;
        else
          EXPECT_EQ(now, was) << "Gaussian " << i << ", component " << k << ", step " << step;
      }
  }
}

TEST_F(AdamTest, RefusesANegativeOrNonFiniteOpacityDecay) {
  host::GaussianModel model(context(), 4);
  host::Adam adam(pipelines());
  for (float decay : {-1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    host::AdamSettings settings;
    settings.opacity_decay = decay;
    engine::CommandBatch batch(context());
    EXPECT_THROW(adam.record(batch, model, settings, 1), engine::EngineError) << decay;
  }
}

TEST_F(AdamTest, GaussiansWithNonFiniteGradientsAreSkippedWhole) {
  std::mt19937 rng(12);
  const uint32_t n = 700;
  const auto params = random_gaussians(rng, n);
  host::GaussianModel model(context(), n);
  model.upload(params);
  host::Adam adam(pipelines());
  const host::AdamSettings settings;
  reference::AdamState expected = reference::adam_initial_state(params);
  std::vector<reference::Params12> max_abs_gradient(n, reference::Params12{1.0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1});
  const float specials[3] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity()};
  std::uniform_int_distribution<int> component(0, 11), special(0, 2);
  Worst worst;
  size_t skipped = 0;
  for (uint32_t step = 1; step <= 5; ++step) {
    auto gradients = random_gradients(rng, n);
    std::vector<bool> bad(n, false);
    for (uint32_t i = step; i < n; i += 13) {  // a different ~8% each step
      floats(gradients[i])[component(rng)] = specials[special(rng)];
      bad[i] = true;
    }
    const auto before_p = model.download(), before_m = model.download_first_moments(),
               before_v = model.download_second_moments();
    model.upload_gradients(gradients);
    engine::CommandBatch batch(context());
    adam.record(batch, model, settings, step);
    batch.submit_and_wait();
    reference::adam_step(expected, gradients, settings, step);
    const auto p = model.download(), m = model.download_first_moments(), v = model.download_second_moments();
    for (uint32_t i = 0; i < n; ++i) {
      if (bad[i]) {
        ++skipped;
        EXPECT_TRUE(bit_equal(p[i], before_p[i]) && bit_equal(m[i], before_m[i]) && bit_equal(v[i], before_v[i]))
            << "Gaussian " << i << " with a non-finite gradient changed at step " << step;
      } else {
        EXPECT_FALSE(bit_equal(p[i], before_p[i])) << "Gaussian " << i << " was not updated at step " << step;
      }
    }
    compare(expected, p, m, v, max_abs_gradient, settings, worst);
  }
  EXPECT_GT(skipped, 200u);
  EXPECT_LE(worst.params, 1e-5);
  EXPECT_LE(worst.first, 1e-5);
  EXPECT_LE(worst.second, 1e-5);
}

TEST_F(AdamTest, ZeroGradientsLeaveParametersInPlace) {
  std::mt19937 rng(13);
  const auto params = random_gaussians(rng, 50);
  host::GaussianModel model(context(), 50);
  model.upload(params);  // gradients and moments are zero
  host::Adam adam(pipelines());
  engine::CommandBatch batch(context());
  for (uint32_t step = 1; step <= 3; ++step) adam.record(batch, model, {}, step);
  batch.submit_and_wait();
  const auto after = model.download();
  for (size_t i = 0; i < params.size(); ++i) EXPECT_TRUE(bit_equal(after[i], params[i])) << i;
}

TEST_F(AdamTest, RejectsStepZeroAndBadBetas) {
  host::GaussianModel model(context(), 4);
  host::Adam adam(pipelines());
  engine::CommandBatch batch(context());
  EXPECT_THROW(adam.record(batch, model, {}, 0), engine::EngineError);
  host::AdamSettings bad;
  bad.beta2 = 1.0f;
  EXPECT_THROW(adam.record(batch, model, bad, 1), engine::EngineError);
  EXPECT_THROW(host::AdamSettings::for_scene(0.0f), engine::EngineError);
}

TEST_F(AdamTest, ModelRejectsSizesThatDoNotFit) {
  host::GaussianModel model(context(), 8);
  std::mt19937 rng(14);
  EXPECT_THROW(model.upload(random_gaussians(rng, 9)), engine::EngineError);
  model.upload(random_gaussians(rng, 5));
  EXPECT_EQ(model.count(), 5u);
  EXPECT_THROW(model.upload_gradients(random_gradients(rng, 4)), engine::EngineError);
  EXPECT_THROW(model.upload_moments(random_gradients(rng, 5), random_gradients(rng, 6)), engine::EngineError);
  EXPECT_THROW(host::GaussianModel(context(), 0), engine::EngineError);
}

TEST_F(AdamTest, AppendKeepsTheLiveGaussiansAndTheirMomentsAndStartsTheNewOnesFresh) {
  host::GaussianModel model(context(), 10);
  std::mt19937 rng(15);
  const auto live = random_gaussians(rng, 6), m1 = random_gradients(rng, 6), m2 = random_gradients(rng, 6);
  model.upload(live);
  model.upload_moments(m1, m2);
  // The spare rows of the live set hold garbage, as after a densify that shrank the model.
  model.upload_gradients(random_gradients(rng, 6));
  const auto added = random_gaussians(rng, 3);
  model.append(added);
  ASSERT_EQ(model.count(), 9u);
  const auto params = model.download(), first = model.download_first_moments(), second = model.download_second_moments();
  const auto gradients = model.download_gradients();
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(bit_equal(params[i], live[i])) << i;
    EXPECT_TRUE(bit_equal(first[i], m1[i])) << i;
    EXPECT_TRUE(bit_equal(second[i], m2[i])) << i;
  }
  const shared::GaussianParams zero{};
  for (size_t i = 6; i < 9; ++i) {
    EXPECT_TRUE(bit_equal(params[i], added[i - 6])) << i;
    EXPECT_TRUE(bit_equal(first[i], zero)) << i;
    EXPECT_TRUE(bit_equal(second[i], zero)) << i;
    EXPECT_TRUE(bit_equal(gradients[i], zero)) << i;
  }
  for (const shared::GaussianStats& s : model.download_stats()) EXPECT_EQ(s.visible_count, 0u);
  EXPECT_THROW(model.append(random_gaussians(rng, 2)), engine::EngineError);  // 11 > 10
  EXPECT_EQ(model.count(), 9u);
  model.append({});
  EXPECT_EQ(model.count(), 9u);
}

}  // namespace
}  // namespace e2egs::testing
