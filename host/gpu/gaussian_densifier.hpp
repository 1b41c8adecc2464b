#pragma once
// Densify + prune on the GPU (3DGS's densify_and_prune), run by the host every K iterations; one
// submit and one 24-byte readback (the new count and the tallies) per call.
//
// Per live Gaussian, from its statistics since the last reset (DensityStats) and its parameters:
//   1. prune if a parameter is non-finite, opacity < min_opacity, max scale >
//      max_world_scale_fraction * scene_extent, or (when enabled) max screen radius >
//      max_screen_radius. A pruned Gaussian never grows.
//   2. else grow if seen at least once and its average gradient norm >= gradient_threshold
//      (3DGS's >=); tested as sum >= threshold * count in float32;
//      clone if max scale <= percent_dense * scene_extent, split otherwise.
//   3. else keep.
// Scale tests compare the max log-scale with log(limit) and the opacity test the logit with
// logit(min_opacity), limits computed in double and rounded to float on the host, so every
// decision is a float comparison that the CPU oracle reproduces exactly.
// Differences from 3DGS, which splits first and prunes the result: a Gaussian over the world
// limit is pruned even when it would split into children under it; the screen radius is tested
// (3DGS resets max_radii2D before testing it, so its test never fires).
//
// Capacity: growth (+1 per clone or split) goes to candidates in source index order while
// `capacity - survivors` allows; later candidates are kept unchanged (`denied`).
//
// Output (written to the model's spare buffers, then swapped in): source index order, a clone
// right after its source, a split's two children in its source's place. Survivors (kept and
// cloned sources) keep their Adam moments; clones and children get zero moments. A clone is a
// bit-exact copy. A child: mean + R(q/|q|) (exp(log_scale) * z), z ~ N(0, I) by Box-Muller from a
// counter-based hash of (seed, step, source index, draw) (optim_shared.h), angle in (-pi, pi]; log-scale minus
// log(1.6) (3DGS: scale / (0.8 N), N = 2); rotation, opacity logit and f_dc copied. Statistics
// and gradients are zeroed afterwards (the gradients' indices no longer match).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "engine/primitives/scan.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/gaussian_model.hpp"

#include <cstdint>
#include <limits>

namespace e2egs::host {

// Defaults: 3DGS / IncEventGS (FACTS section 2) where they agree.
struct DensifySettings {
  // Scene radius the scale limits are relative to (3DGS: 1.1 x the largest camera-centre
  // distance from their mean). Must be positive.
  float scene_extent = 1.0f;
  // Average gradient norm that triggers growth, in the units DensityStats accumulated (3DGS's
  // 2e-4 is for NDC gradients: ScreenGradientScale::ndc).
  float gradient_threshold = 2e-4f;
  // Clone at or below this fraction of the extent (max scale), split above it.
  float percent_dense = 0.01f;
  // Prune below this opacity. 3DGS's 0.005 rather than IncEventGS's 0.1: the opacity reset sets
  // opacities to 0.01, and a threshold above that would prune every Gaussian that has not
  // recovered by the next densify step. In [0, 1); 0 prunes nothing on opacity.
  float min_opacity = 0.005f;
  // Prune when the max scale exceeds this fraction of the extent; infinity: never. 3DGS: 0.1, tested
  // only once the first opacity reset has passed (with the screen test).
  float max_world_scale_fraction = 0.1f;
  // Prune when the largest screen radius seen exceeds this many pixels; 0: never (3DGS: 20,
  // once the first opacity reset has passed).
  uint32_t max_screen_radius = 0;
  // No growth beyond this many Gaussians (pruning still runs when the model holds more); 0: the
  // model's capacity.
  uint32_t max_count = 0;
};

struct DensifyResult {
  uint32_t cloned = 0;  // clones added
  uint32_t split = 0;   // sources split (each replaced by 2 children)
  uint32_t pruned = 0;  // sources removed
  uint32_t denied = 0;  // growth candidates kept unchanged for lack of capacity
  uint32_t count = 0;   // Gaussians after the step: before - pruned + cloned + split
};

class Densifier {
 public:
  // Scratch for models of up to max_capacity Gaussians.
  Densifier(engine::PipelineCache& cache, uint32_t max_capacity);

  // One densify + prune step (above). `step` and `seed` key the split sampling: the same model,
  // settings, step and seed give bit-identical results.
  DensifyResult run(GaussianModel& model, const DensifySettings& settings, uint32_t step, uint64_t seed,
                    engine::Profiler* profiler = nullptr);

 private:
  const engine::Context& context_;
  uint32_t max_capacity_;
  engine::Scan scan_;
  const engine::ComputePipeline& classify_;
  const engine::ComputePipeline& resolve_;
  const engine::ComputePipeline& scatter_;
  engine::Buffer decisions_, grow_ranks_, offsets_, counters_, readback_;
  engine::Scan::Scratch scan_scratch_;
};

}  // namespace e2egs::host
