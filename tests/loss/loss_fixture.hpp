#pragma once
// Inputs, GPU runs and oracle results for the GPU event-loss tests (host/gpu/event_loss.hpp
// against tests/reference/loss_reference.hpp).

#include "host/gpu/event_loss.hpp"
#include "tests/gpu_test.hpp"
#include "tests/reference/loss_reference.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace e2egs::testing {

// Host planes, width * height floats each, row-major.
struct LossPlanes {
  uint32_t width = 0, height = 0;
  std::vector<float> intensity0, intensity1, alpha0, alpha1, events, edges;
  size_t pixels() const { return size_t{width} * height; }
};

// Two renders of a smooth pattern, the second shifted by a fraction of a pixel, with dark areas
// (lin-log's linear branch), a tenth of the pixels on either side of the lin-log knee, random
// alphas, E = 0.8 E_hat + noise and a sparse edge map.
LossPlanes random_loss_planes(uint32_t width, uint32_t height, uint32_t seed, host::IntensityTransform transform);

// The smallest float K with 255 K >= 20 exactly: where lin-log changes branch.
float linlog_knee_float();

// One GPU evaluation laid out as a renderer and a trainer would: each intensity plane at the start
// of a render buffer with its alpha plane right after (offset width * height * 4, unaligned for odd
// sizes), E and M at odd offsets inside one buffer, the result in slot kSlot of kSlots, the two
// gradients at odd offsets inside one buffer. The results range starts one LossResult into its
// buffer (not at a multiple of 256 bytes). Every output buffer starts as garbage.
struct LossRun {
  static constexpr uint32_t kSlots = 4, kSlot = 2;
  static constexpr size_t kHead = 3, kGap = 5, kTail = 7;  // garbage floats around the gradients
  std::vector<shared::LossResult> results;                 // all kSlots of the range
  shared::LossResult before_results;                        // the element before the range
  std::vector<float> gradients;                            // the whole buffer, margins included
  std::vector<float> grad0, grad1, events_hat, mask;
};

struct LossRunOptions {
  bool bind_alpha = true;      // false: alpha planes unbound (alpha_threshold must be <= 0)
  bool bind_edges = true;      // false: edge map unbound (beta must be 0)
  bool gradients = true;       // false: forward only
};

LossRun run_event_loss(const engine::Context& context, engine::PipelineCache& cache, const LossPlanes& planes,
                       const host::EventLossSettings& settings, float gradient_weight, const LossRunOptions& options = {});

struct LossExpected {
  reference::LossResult loss;
  reference::Image events_hat, mask, grad0, grad1;
};

// The oracle on the same float inputs, with the GPU's mask rule (float comparisons) and the
// gradients times the weight. With beta == 0 the oracle gets M = 0, as the GPU never reads M.
LossExpected expected_event_loss(const LossPlanes& planes, const host::EventLossSettings& settings,
                                 float gradient_weight);

reference::Image to_image(const std::vector<float>& values, uint32_t width, uint32_t height);

// Largest |gpu - ref| over pixels where both are finite; counts pixels whose NaN-ness or infinity
// differs in `mismatches`.
struct PlaneError {
  double max_abs = 0;
  size_t mismatches = 0;
  size_t worst = 0;  // pixel index of max_abs
};
PlaneError plane_error(const std::vector<float>& gpu, const reference::Image& ref);

}  // namespace e2egs::testing
