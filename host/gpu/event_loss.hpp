#pragma once
// Event synthesis and the E2EGS loss (paper Sec. 3.4) on the GPU, forward and backward: the
// kernels of shaders/loss/ (conventions in loss_shared.h, oracle tests/reference/loss_reference.hpp)
// recorded into the caller's batch, so that several windows are evaluated in one submit and the
// gradients feed the splatting backward pass without a host round trip.
//
//   E_hat = L(I1) - L(I0),  w = 1 + beta M,  Omega = pixels the mask counts,
//   L_edge = (1 / |Omega|) sum_Omega w (E_hat - E)^2,  L_dssim = 1 - (1 / |Omega|) sum_Omega SSIM(E, E_hat),
//   L = (1 - lambda) L_edge + lambda L_dssim;
// with blur_share gamma > 0, L_edge = (1 / |Omega|) sum_Omega w ((1 - gamma) (E_hat - E)^2 +
//   gamma kappa (G*E_hat - G*E)^2), G SSIM's 11 x 11 window and kappa = 1 / sum(taps^2).
// SSIM uses the whole image (a masked pixel still enters its neighbours' 11 x 11 windows, and a NaN
// there reaches their SSIM); a NaN at a masked pixel leaves L_edge finite. |Omega| = 0 gives zero
// losses and zero gradients.

#include "engine/buffer.hpp"
#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "shaders/loss/loss_shared.h"

#include <cstdint>
#include <vector>

namespace e2egs::host {

enum class IntensityTransform : uint32_t {
  LinLog = LOSS_LOG_LINLOG,  // x = 255 I: x ln(20) / 20 below x = 20, ln x above (no log(0))
  Log = LOSS_LOG_PLAIN,      // log(log_epsilon + I)
};

// Not in the paper (FACTS section 1): beta and lambda are this engine's choices.
struct EventLossSettings {
  IntensityTransform transform = IntensityTransform::LinLog;
  float log_epsilon = 1e-3f;   // Log only; the oracle's kLogEpsilon
  float beta = 1.0f;           // edge weight w = 1 + beta M: edge pixels count up to twice; 0: M unused
  float lambda = 0.2f;         // D-SSIM share, 3DGS's value; 0: L2 only, 1: D-SSIM only
  // gamma: share of L_edge compared on the maps blurred by SSIM's window (sigma 1.5 px), kappa w
  // (G*E_hat - G*E)^2 with kappa = 1 / sum(taps^2); 0: the sharp L2 only (the paper's).
  float blur_share = 0.0f;
  uint32_t border = 0;         // pixels closer than this to an image side are not counted
  float alpha_threshold = 0;   // > 0: counted only where both renders' alpha exceeds it; <= 0: alphas unused
};

// Per-pixel planes: width * height floats, row-major, at the start of each range (a range may be
// longer; the rest is not read). Offsets must be multiples of 4 bytes, sizes explicit.
struct EventLossInputs {
  engine::BufferRange intensity0, intensity1;  // renders at the window start and end
  engine::BufferRange alpha0, alpha1;          // their alphas; unbound (default) when alpha_threshold <= 0
  engine::BufferRange events;                  // measured event map E
  engine::BufferRange edges;                   // edge map M in [0, 1]; with beta == 0 it is not read and
                                               // may be unbound or any buffer at all
};

struct EventLossOutputs {
  // An array of shared::LossResult (offset a multiple of 16 bytes); record() writes element `slot`.
  engine::BufferRange results;
  // dL/dI0 and dL/dI1 times the gradient weight, written (not accumulated); width * height floats
  // each. Both unbound: forward only.
  engine::BufferRange grad_intensity0, grad_intensity1;
};

class EventLoss {
 public:
  // Scratch for one image size. Throws std::invalid_argument for an empty image or one whose
  // scratch exceeds the device's storage-buffer range.
  EventLoss(const engine::Context& context, engine::PipelineCache& cache, uint32_t width, uint32_t height);

  // Records forward ("loss forward": synthesis, mask, SSIM, tile sums, result slot) and backward
  // ("loss backward") with barriers before and after, so inputs written earlier in the batch are
  // seen and the outputs can be read by whatever is recorded next. Evaluations recorded one after
  // another share this object's scratch safely (the barriers order them). Throws
  // std::invalid_argument naming the input that is missing, misaligned, too small, or overlapping
  // an output, or the setting that is not finite.
  void record(engine::CommandBatch& batch, const EventLossInputs& inputs, const EventLossOutputs& outputs,
              const EventLossSettings& settings, uint32_t slot, float gradient_weight);

  uint32_t width() const noexcept { return width_; }
  uint32_t height() const noexcept { return height_; }
  size_t pixels() const noexcept { return size_t{width_} * height_; }

  // E_hat and the mask (1.0 counted, 0.0 not) of the last recorded evaluation, valid once its batch
  // has run and until the next evaluation runs; width * height floats each (synchronous).
  std::vector<float> download_events_hat() const;
  std::vector<float> download_mask() const;
  // The same on the device: vec2 (E_hat, m) per pixel, row-major.
  const engine::Buffer& events_hat_and_mask() const noexcept { return pixels_; }

 private:
  std::vector<float> download_pixel_component(uint32_t component) const;

  const engine::Context& context_;
  uint32_t width_, height_, tiles_x_, tiles_y_;
  const engine::ComputePipeline& forward_;
  const engine::ComputePipeline& finalize_;
  const engine::ComputePipeline& backward_;
  engine::Buffer pixels_;  // vec2 per pixel (loss_shared.h)
  engine::Buffer terms_;   // vec4 per pixel, then one per tile
};

// `count` LossResult elements from `results` (any buffer; synchronous, for tests and tools).
std::vector<shared::LossResult> download_loss_results(const engine::Context& context, const engine::Buffer& results,
                                                      uint32_t count, VkDeviceSize byte_offset = 0);

}  // namespace e2egs::host
