#pragma once
// Edge maps on the GPU (paper Sec. 3.2): the kernels of shaders/edges/ driven so that every
// decision matches the double-precision reference host::compute_edge_map (host/edges/edge_map.hpp).
//
// Input: T = params.windows event maps already on the device, [window][pixel] floats (the layout
// of EventMapBuffers::maps). Three submits, split where a threshold is needed:
//   1. "edges/blur":   input check, blur of every E_t, D_t; "edges/scores": patch scores and
//                      peaks (read back)
//   2. "edges/raw":    M_raw (R / sqrt(C) over the edge patches, normalised by engine::Reduce
//                      MaxFloat), S = G_post * M_raw (read back)
//   3. "edges/post":   kept, closing, fill, M normalised (raw, map and masks read back)
// The thresholds (tau and the pixel gate from the patch scores and peaks, Otsu on the non-zero S)
// are computed on the host from those small readbacks with the reference's own functions
// (patch_threshold, pixel_gate, otsu_threshold), so
// the GPU and the reference apply the same rule to the same kind of values.

#include "engine/buffer.hpp"
#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "engine/primitives/reduce.hpp"
#include "host/edges/edge_map.hpp"

#include <cstdint>
#include <vector>

namespace e2egs::host {

// Device storage for edge maps of one image size and one parameter set, reusable across calls.
// Throws std::invalid_argument for the parameters the reference rejects (same rules).
struct EdgeMapBuffers {
  EdgeMapBuffers(const engine::Context& context, SensorSize size, const EdgeMapParams& params);

  SensorSize size;
  EdgeMapParams params;
  uint32_t stride = 0;
  std::vector<uint32_t> x_origins, y_origins;  // patch_origins of each axis
  uint32_t regular_columns = 0, regular_rows = 0;  // origins on the stride grid
  std::vector<float> taps;                     // gaussian_kernel(sigma), then (sigma_post), as float
  uint32_t radius = 0, radius_post = 0;

  engine::Buffer taps_buffer, origins;
  engine::Buffer rows;      // float[T][pixels]: horizontal blur pass
  engine::Buffer blurred;   // float[T][pixels]: B_t
  engine::Buffer diffs;     // float[T - 1][pixels]: D_t
  engine::Buffer scores;    // float[rows * columns]: C(P), row-major over the patch grid
  engine::Buffer peaks;     // float[rows * columns]: max over P of max_t D_t
  engine::Buffer raw;       // float[pixels]: M_raw, normalised to max 1
  engine::Buffer smoothed;  // float[pixels]: S
  engine::Buffer kept, mask, support;  // uint[pixels]: S > threshold, scratch, closing of kept
  engine::Buffer map;       // float[pixels]: M
  engine::Buffer peak_raw, peak_map;  // float: max M_raw and max M before normalisation
  engine::Buffer flags;     // uint: EDGE_CHECK_* of the input maps
  engine::Buffer readback;  // host-visible: everything the host reads, see edge_maps.cpp
  engine::Reduce::Scratch reduce_scratch;

  size_t pixels() const noexcept { return size_t{size.width} * size.height; }
  uint32_t patch_count() const noexcept { return static_cast<uint32_t>(x_origins.size() * y_origins.size()); }
};

class EdgeMapKernels {
 public:
  explicit EdgeMapKernels(engine::PipelineCache& cache);

  // Edge map of the T maps in `maps` (exactly T * pixels floats). Device outputs stay in
  // `buffers` (raw, map, scores, support); the returned result mirrors the reference's fields.
  // Throws std::invalid_argument, as the reference does, for a wrong-sized input, a non-finite
  // value in a map, or all-zero maps; these are found by a check kernel in the first submit, so
  // the later submits do not run. Also throws when a finite input overflows float (a non-finite
  // patch score), which the double reference would accept. Profiler passes: see above.
  EdgeMapResult compute(const engine::BufferRange& maps, EdgeMapBuffers& buffers,
                        engine::Profiler* profiler = nullptr) const;

 private:
  const engine::Context& context_;
  engine::Reduce reduce_;
  const engine::ComputePipeline& blur_rows_;
  const engine::ComputePipeline& blur_cols_;
  const engine::ComputePipeline& diff_;
  const engine::ComputePipeline& check_;
  const engine::ComputePipeline& variance_;
  const engine::ComputePipeline& raw_;
  const engine::ComputePipeline& normalise_;
  const engine::ComputePipeline& keep_;
  const engine::ComputePipeline& morph_rows_;
  const engine::ComputePipeline& morph_cols_;
  const engine::ComputePipeline& fill_;
};

}  // namespace e2egs::host
