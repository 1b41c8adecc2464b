#pragma once
// Typed wrappers of the optimiser's per-iteration kernels (shaders/optim/) over a GaussianModel:
// Adam, densification statistics, opacity reset. Densify + prune is in gaussian_densifier.hpp.
// All of them record into the caller's batch and read nothing back, so a training iteration
// stays one submit. Learning-rate schedules are the caller's: pass the rates of each step.

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "host/gpu/gaussian_model.hpp"

#include <cstdint>

namespace e2egs::host {

// One learning rate per parameter group. Defaults: IncEventGS / 3DGS (FACTS section 2).
struct AdamSettings {
  float lr_means = 1.6e-4f;  // times the scene scale: use for_scene()
  float lr_log_scales = 5e-3f;
  float lr_rotation = 1e-3f;  // the raw quaternion
  float lr_opacity = 5e-2f;   // the opacity logit
  float lr_f_dc = 2.5e-3f;    // the DC colour coefficient
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float epsilon = 1e-15f;  // 3DGS's; torch's default 1e-8 would damp components whose gradients are below ~1e-8
  // Adds decay x sum_i opacity_i to the loss (through the opacity gradient): Gaussians the loss
  // does not need fade and are pruned, the rest are held by the loss. 0: off (3DGS).
  float opacity_decay = 0.0f;

  // The defaults with lr_means scaled by the scene extent (3DGS: spatial_lr_scale).
  static AdamSettings for_scene(float scene_scale);
};

class Adam {
 public:
  explicit Adam(engine::PipelineCache& cache);

  // One step of Adam over the model's live Gaussians, in place; `step` counts from 1 and sets the
  // bias correction (one global step, as 3DGS: Gaussians added by densify share it). A Gaussian
  // whose gradient has a NaN or Inf component keeps its parameters and moments unchanged.
  // Gradients under ~1e-19 square to float32 denormals and may flush to zero on the device.
  void record(engine::CommandBatch& batch, const GaussianModel& model, const AdamSettings& settings,
              uint32_t step) const;

 private:
  const engine::ComputePipeline& adam_;
};

// Converts the backward's pixel-space mean gradient into the space the densify threshold is
// expressed in. 3DGS thresholds the gradient of the NDC mean (2e-4): pixel = ((ndc + 1) size - 1)
// / 2, so dL/dndc = dL/dpixel * size / 2.
struct ScreenGradientScale {
  float x = 1.0f, y = 1.0f;
  static ScreenGradientScale ndc(uint32_t width, uint32_t height) {
    return {0.5f * static_cast<float>(width), 0.5f * static_cast<float>(height)};
  }
};

class DensityStats {
 public:
  explicit DensityStats(engine::PipelineCache& cache);

  // After one render's backward. `projected`: the renderer's ProjectedGaussian buffer of that
  // render (radius > 0: visible); `mean2d_gradient`: 2 floats per Gaussian, dL/d(mean2D) in
  // pixels, x and y interleaved; both for the model's live Gaussians, in its order. A Gaussian
  // with a non-finite gradient keeps its statistics. The caller orders this after the backward
  // with a barrier, and adds one before the statistics are read.
  void record(engine::CommandBatch& batch, const GaussianModel& model, const engine::Buffer& projected,
              const engine::Buffer& mean2d_gradient, ScreenGradientScale scale) const;
  // Zeroes the statistics (densify does this itself).
  void record_reset(engine::CommandBatch& batch, const GaussianModel& model) const;

 private:
  const engine::ComputePipeline& stats_;
};

class OpacityReset {
 public:
  explicit OpacityReset(engine::PipelineCache& cache);

  // opacity = min(opacity, max_opacity) for every live Gaussian (in logit form) and the opacity
  // moments zeroed. 3DGS: max_opacity 0.01, every 3000 iterations (the caller schedules it).
  void record(engine::CommandBatch& batch, const GaussianModel& model, float max_opacity = 0.01f) const;

 private:
  const engine::ComputePipeline& reset_;
};

}  // namespace e2egs::host
