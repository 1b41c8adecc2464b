#pragma once
// The backward (VJP) of one render (shaders/splat/*_backward*, conventions in
// splat_backward_shared.h): from per-pixel gradients of a SplatFrame's intensity (and optionally
// alpha and depth) to
//   - gradients of every GaussianParams field, ADDED to a gradient buffer of that layout (so that
//     the renders of an iteration accumulate; the caller zero-fills it once per step),
//   - the screen-space mean gradient per Gaussian (2 floats, written; densification reads it),
//   - the camera-pose gradient of the render, a 6-vector [rho; theta] for the left perturbation
//     T_cw <- Exp(delta) T_cw (written).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "shaders/splat/splat_backward_shared.h"

namespace e2egs::host {

enum class GradientAccumulation {
  // Per-entry gradient slots summed per Gaussian in a fixed order: bit-reproducible, no atomics,
  // 32 bytes per tile intersection of scratch. The default.
  EntrySlots,
  // Float atomic add into per-Gaussian accumulators (faster where atomics are cheap; the order of
  // additions, so the last bits, vary between runs). Needs shaderBufferFloat32AtomicAdd.
  FloatAtomics,
  // The same accumulators through a compare-and-swap loop, for devices without float atomics.
  CompareAndSwap,
};
// How the rasteriser's VJP sums each entry's gradient components over a subgroup: a butterfly
// that yields all 8 sums with 7 shuffles (the default; used where subgroups have >= 8 lanes), or
// one reduction per component (every device; a 1.7-1.9x slower backward on lavapipe). Results agree to float
// rounding; each is deterministic.
enum class SubgroupSums { Butterfly, PerComponent };

// How the rasteriser's VJP is laid out on the device; the defaults suit it.
struct SplatBackwardKernel {
  SubgroupSums sums = SubgroupSums::Butterfly;
  // Pixels each invocation owns (a power of two up to the tile's edge: a column of TILE / that
  // many rows of the tile); their shares of an entry's gradient add up in registers before any
  // cross-lane sum. 0: by device: the tile's edge on CPU devices (lavapipe runs a workgroup's
  // invocations as 8-wide vectors on one core, so fewer, longer invocations save the cross-lane
  // sums, the partials and the work at each barrier: with 16 px tiles a 2.5-2.7x faster backward
  // than 1 at 346x260/20k), 1 elsewhere (a GPU wants the threads). The workgroup, TILE x TILE /
  // this many invocations, must be whole subgroups: the sums shuffle across every lane, so on CPU
  // devices the default is fewer pixels where a column a lane would leave part of one (llvmpipe on
  // AVX-512 runs 16 lanes: 4 pixels each in 8 px tiles).
  uint32_t pixels_per_invocation = 0;
};
// For tiles of tile_size pixels (a splat_tile_size result) on `device`; throws EngineError for a
// count that is not a power of two up to the tile's edge or leaves a partial subgroup.
uint32_t backward_pixels_per_invocation(const engine::DeviceInfo& device, const SplatBackwardKernel& kernel,
                                        uint32_t tile_size);
inline uint32_t backward_pixels_per_invocation(const engine::Context& context, const SplatBackwardKernel& kernel,
                                               uint32_t tile_size) {
  return backward_pixels_per_invocation(context.info(), kernel, tile_size);
}

// FloatAtomics where the device has them, CompareAndSwap otherwise.
GradientAccumulation atomic_accumulation(const engine::Context& context);
const char* to_string(GradientAccumulation accumulation);

struct SplatBackwardTargets {
  engine::BufferRange param_gradients;   // GaussianParams layout, accumulated
  engine::BufferRange mean2d_gradients;  // 2 floats per Gaussian, written
  const engine::Buffer* pose_gradients = nullptr;  // 6 floats written at float index pose_offset
  uint32_t pose_offset = 0;                          // (a float index: binding offsets must be aligned)
};

class SplatBackward {
 public:
  // For frames of a renderer with these tiles (tile_size: see splat_tile_size; 0: by device).
  SplatBackward(const engine::Context& context, engine::PipelineCache& cache, uint32_t max_gaussians,
                uint32_t tile_size = 0, GradientAccumulation accumulation = GradientAccumulation::EntrySlots,
                const SplatBackwardKernel& kernel = {});

  GradientAccumulation accumulation() const noexcept { return accumulation_; }
  uint32_t tile_size() const noexcept { return tile_size_; }

  // Grows the scratch for `frame`'s intersections. Call it between submits, never while a
  // recorded batch still uses the scratch.
  void reserve(const SplatFrame& frame);

  // Records the backward of `frame` (which must have been rendered from `gaussians`, and
  // reserve()d). pixel_gradients holds the dL/dintensity plane, followed by the dL/dalpha and
  // dL/ddepth planes (camera plane_stride() floats apart) when their SPLAT_PIXEL_GRADIENT_* bits
  // are set in `planes`.
  void record(engine::CommandBatch& batch, const SplatFrame& frame, const engine::Buffer& gaussians,
              const engine::BufferRange& pixel_gradients, uint32_t planes, const SplatBackwardTargets& targets);

 private:
  const engine::Context& context_;
  uint32_t max_gaussians_;
  uint32_t tile_size_;
  GradientAccumulation accumulation_;
  const engine::ComputePipeline& rasterize_backward_;
  const engine::ComputePipeline& project_backward_;
  const engine::ComputePipeline& pose_reduce_;
  engine::Buffer gradients_2d_, pose_terms_;
  uint32_t gradient_slots_ = 0;
};

}  // namespace e2egs::host
