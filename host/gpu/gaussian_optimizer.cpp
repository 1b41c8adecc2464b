#include "host/gpu/gaussian_optimizer.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace e2egs::host {

using engine::BufferRange;

namespace {
engine::Groups per_gaussian(const engine::CommandBatch& batch, uint32_t count) {
  return engine::linear_groups(batch.context().info(), count, OPTIM_WORKGROUP_SIZE);
}

void require_entries(const engine::Buffer& buffer, size_t bytes_per_gaussian, uint32_t count, const char* what) {
  if (buffer.size() < VkDeviceSize{count} * bytes_per_gaussian)
    throw engine::EngineError(fmt::format("{} buffer '{}' has {} bytes, {} Gaussians need {}", what, buffer.name(),
                                          buffer.size(), count, VkDeviceSize{count} * bytes_per_gaussian));
}
}  // namespace

AdamSettings AdamSettings::for_scene(float scene_scale) {
  if (!(scene_scale > 0.0f) || !std::isfinite(scene_scale))
    throw engine::EngineError(fmt::format("Adam: scene scale must be positive and finite, got {}", scene_scale));
  AdamSettings s;
  s.lr_means *= scene_scale;
  return s;
}

Adam::Adam(engine::PipelineCache& cache) : adam_(cache.get({"optim/adam", 4, sizeof(shared::AdamPush)})) {}

void Adam::record(engine::CommandBatch& batch, const GaussianModel& model, const AdamSettings& settings,
                  uint32_t step) const {
  if (step == 0) throw engine::EngineError("Adam: steps count from 1 (the bias correction of step 0 divides by 0)");
  if (!(settings.beta1 >= 0.0f && settings.beta1 < 1.0f) || !(settings.beta2 >= 0.0f && settings.beta2 < 1.0f))
    throw engine::EngineError(
        fmt::format("Adam: betas must lie in [0, 1), got {} and {}", settings.beta1, settings.beta2));
  if (!(settings.opacity_decay >= 0.0f) || !std::isfinite(settings.opacity_decay))
    throw engine::EngineError(
        fmt::format("Adam: opacity decay must be finite and >= 0, got {}", settings.opacity_decay));
  if (model.count() == 0) return;
  shared::AdamPush p{};
  p.lr_means = settings.lr_means;
  p.lr_log_scales = settings.lr_log_scales;
  p.lr_rotation = settings.lr_rotation;
  p.lr_opacity = settings.lr_opacity;
  p.lr_f_dc = settings.lr_f_dc;
  p.beta1 = settings.beta1;
  p.beta2 = settings.beta2;
  p.epsilon = settings.epsilon;
  // In double: 1 - 0.999^t loses most of float's digits for small t.
  p.inv_bias_correction1 = static_cast<float>(1.0 / (1.0 - std::pow(double{settings.beta1}, double(step))));
  p.inv_bias_correction2 = static_cast<float>(1.0 / (1.0 - std::pow(double{settings.beta2}, double(step))));
  p.count = model.count();
  p.opacity_decay = settings.opacity_decay;
  batch.dispatch(adam_,
                 {BufferRange(model.params()), BufferRange(model.gradients()), BufferRange(model.first_moments()),
                  BufferRange(model.second_moments())},
                 p, per_gaussian(batch, p.count));
}

DensityStats::DensityStats(engine::PipelineCache& cache)
    : stats_(cache.get({"optim/density_stats", 3, sizeof(shared::DensityStatsPush)})) {}

void DensityStats::record(engine::CommandBatch& batch, const GaussianModel& model, const engine::Buffer& projected,
                          const engine::Buffer& mean2d_gradient, ScreenGradientScale scale) const {
  const uint32_t count = model.count();
  if (count == 0) return;
  require_entries(projected, sizeof(shared::ProjectedGaussian), count, "density stats: projected");
  require_entries(mean2d_gradient, 2 * sizeof(float), count, "density stats: mean2d gradient");
  const shared::DensityStatsPush p{scale.x, scale.y, count, 0};
  batch.dispatch(stats_, {BufferRange(projected), BufferRange(mean2d_gradient), BufferRange(model.stats())}, p,
                 per_gaussian(batch, count));
}

void DensityStats::record_reset(engine::CommandBatch& batch, const GaussianModel& model) const {
  batch.fill(BufferRange(model.stats()), 0);
}

OpacityReset::OpacityReset(engine::PipelineCache& cache)
    : reset_(cache.get({"optim/opacity_reset", 3, sizeof(shared::OpacityResetPush)})) {}

void OpacityReset::record(engine::CommandBatch& batch, const GaussianModel& model, float max_opacity) const {
  if (!(max_opacity > 0.0f && max_opacity < 1.0f))
    throw engine::EngineError(fmt::format("opacity reset: max opacity must lie in (0, 1), got {}", max_opacity));
  if (model.count() == 0) return;
  const double o = max_opacity;
  const shared::OpacityResetPush p{static_cast<float>(std::log(o / (1.0 - o))), model.count()};
  batch.dispatch(reset_,
                 {BufferRange(model.params()), BufferRange(model.first_moments()), BufferRange(model.second_moments())},
                 p, per_gaussian(batch, p.count));
}

}  // namespace e2egs::host
