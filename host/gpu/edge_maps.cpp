#include "host/gpu/edge_maps.hpp"

#include "shaders/edges/edge_shared.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace e2egs::host {

using engine::BufferRange;

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("edge map (GPU): " + what); }

// The reference's parameter rules (host/edges/edge_map.cpp, check_params).
void check_params(SensorSize size, const EdgeMapParams& params) {
  if (size.width == 0 || size.height == 0) fail("image size is zero");
  if (params.windows < 2) fail(fmt::format("needs T >= 2 event maps (params.windows = {})", params.windows));
  if (params.patch_size == 0) fail("patch size is 0");
  if (params.patch_size > size.width || params.patch_size > size.height)
    fail(fmt::format("patch size {} exceeds the image {}x{}", params.patch_size, size.width, size.height));
  if (!(params.overlap >= 0.0 && params.overlap < 1.0))
    fail(fmt::format("overlap must lie in [0, 1), got {}", params.overlap));
  for (double s : {params.sigma, params.sigma_post, params.mad_k, params.noise_k, params.pixel_k})
    if (!std::isfinite(s) || s < 0.0) fail("sigma, sigma_post, mad_k, noise_k and pixel_k must be finite and >= 0");
}

// The float f with (v > f) == (double(v) > t) for every float v: t rounded toward -inf.
float threshold_float(double t) {
  float f = static_cast<float>(t);
  if (static_cast<double>(f) > t) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

// Byte offsets of what the host reads in EdgeMapBuffers::readback.
struct ReadbackLayout {
  size_t flags = 0, scores, peaks, smoothed, raw, map, kept, support, bytes;
  ReadbackLayout(size_t pixels, size_t patches)
      : scores(16),
        peaks(scores + 4 * patches),
        smoothed(peaks + 4 * patches),
        raw(smoothed + 4 * pixels),
        map(raw + 4 * pixels),
        kept(map + 4 * pixels),
        support(kept + 4 * pixels),
        bytes(support + 4 * pixels) {}
};

template <typename T>
std::vector<T> read_back(const engine::Buffer& buffer, size_t offset, size_t count) {
  std::vector<T> out(count);
  std::memcpy(out.data(), buffer.mapped() + offset, count * sizeof(T));
  return out;
}

ScalarMap to_scalar_map(SensorSize size, const std::vector<float>& values) {
  ScalarMap m(size.width, size.height);
  std::copy(values.begin(), values.end(), m.values.begin());
  return m;
}

BinaryMask to_mask(SensorSize size, const std::vector<uint32_t>& values) {
  BinaryMask m(size.width, size.height);
  std::transform(values.begin(), values.end(), m.values.begin(), [](uint32_t v) { return uint8_t(v != 0); });
  return m;
}

uint32_t regular_count(uint32_t extent, uint32_t p, uint32_t stride) { return (extent - p) / stride + 1; }

}  // namespace

EdgeMapBuffers::EdgeMapBuffers(const engine::Context& context, SensorSize image, const EdgeMapParams& p)
    : size(image), params(p) {
  check_params(size, params);
  stride = patch_stride(params.patch_size, params.overlap);
  x_origins = patch_origins(size.width, params.patch_size, stride);
  y_origins = patch_origins(size.height, params.patch_size, stride);
  regular_columns = regular_count(size.width, params.patch_size, stride);
  regular_rows = regular_count(size.height, params.patch_size, stride);
  // Taps exactly as the reference builds them, rounded once to float.
  for (double sigma : {params.sigma, params.sigma_post}) {
    const std::vector<double> t = gaussian_kernel(sigma);
    (taps.empty() ? radius : radius_post) = static_cast<uint32_t>(t.size() / 2);
    for (double v : t) taps.push_back(static_cast<float>(v));
  }
  std::vector<uint32_t> all_origins = x_origins;
  all_origins.insert(all_origins.end(), y_origins.begin(), y_origins.end());

  const size_t n = pixels();
  const size_t t = params.windows;
  taps_buffer = engine::device_buffer<float>(context, taps.size(), "edge taps");
  origins = engine::device_buffer<uint32_t>(context, all_origins.size(), "edge patch origins");
  rows = engine::device_buffer<float>(context, t * n, "edge blur rows");
  blurred = engine::device_buffer<float>(context, t * n, "edge blurred maps");
  diffs = engine::device_buffer<float>(context, (t - 1) * n, "edge temporal differences");
  scores = engine::device_buffer<float>(context, patch_count(), "edge patch scores");
  peaks = engine::device_buffer<float>(context, patch_count(), "edge patch peaks");
  raw = engine::device_buffer<float>(context, n, "edge M_raw");
  smoothed = engine::device_buffer<float>(context, n, "edge smoothed");
  kept = engine::device_buffer<uint32_t>(context, n, "edge kept");
  mask = engine::device_buffer<uint32_t>(context, n, "edge mask scratch");
  support = engine::device_buffer<uint32_t>(context, n, "edge support");
  map = engine::device_buffer<float>(context, n, "edge M");
  peak_raw = engine::device_buffer<float>(context, 1, "edge peak M_raw");
  peak_map = engine::device_buffer<float>(context, 1, "edge peak M");
  flags = engine::device_buffer<uint32_t>(context, 1, "edge input flags");
  readback = engine::Buffer(context, ReadbackLayout(n, patch_count()).bytes, engine::MemoryUsage::Readback,
                            "edge readback");
  reduce_scratch = engine::Reduce::Scratch(context);
  engine::upload(context, taps_buffer, taps);
  engine::upload(context, origins, all_origins);
}

EdgeMapKernels::EdgeMapKernels(engine::PipelineCache& cache)
    : context_(cache.context()),
      reduce_(cache),
      blur_rows_(cache.get({"edges/blur_rows", 3, sizeof(shared::EdgeBlurPush)})),
      blur_cols_(cache.get({"edges/blur_cols", 3, sizeof(shared::EdgeBlurPush)})),
      diff_(cache.get({"edges/temporal_diff", 2, sizeof(shared::EdgeDiffPush)})),
      check_(cache.get({"edges/check_maps", 2, sizeof(shared::EdgeCheckPush)})),
      variance_(cache.get({"edges/patch_variance", 4, sizeof(shared::EdgePatchPush)})),
      raw_(cache.get({"edges/raw_map", 4, sizeof(shared::EdgePatchPush)})),
      normalise_(cache.get({"edges/normalise", 2, sizeof(shared::EdgeNormalisePush)})),
      keep_(cache.get({"edges/keep", 2, sizeof(shared::EdgeKeepPush)})),
      morph_rows_(cache.get({"edges/morph_rows", 2, sizeof(shared::EdgeMorphPush)})),
      morph_cols_(cache.get({"edges/morph_cols", 2, sizeof(shared::EdgeMorphPush)})),
      fill_(cache.get({"edges/closing_fill", 4, sizeof(shared::EdgeFillPush)})) {}

EdgeMapResult EdgeMapKernels::compute(const BufferRange& maps, EdgeMapBuffers& b, engine::Profiler* profiler) const {
  const EdgeMapParams& params = b.params;
  const uint32_t w = b.size.width, h = b.size.height;
  const uint32_t pixels = static_cast<uint32_t>(b.pixels());
  const uint32_t t_count = params.windows;
  const uint32_t patches = b.patch_count();
  const uint32_t columns = static_cast<uint32_t>(b.x_origins.size());
  const uint32_t rows = static_cast<uint32_t>(b.y_origins.size());
  const VkDeviceSize map_bytes = VkDeviceSize{t_count} * pixels * sizeof(float);
  if (maps.size != map_bytes)
    fail(fmt::format("the input holds {} bytes, expected {} event maps of {}x{} floats = {} bytes", maps.size,
                     t_count, w, h, map_bytes));

  const engine::DeviceInfo& device = context_.info();
  auto groups = [&](uint64_t items) { return engine::linear_groups(device, items, EDGE_WORKGROUP_SIZE); };
  const ReadbackLayout layout(pixels, patches);
  auto to_readback = [&](engine::CommandBatch& batch, const engine::Buffer& src, size_t offset, size_t bytes) {
    batch.copy(BufferRange(src, 0, bytes), BufferRange(b.readback, offset, bytes));
  };
  auto blur = [&](engine::CommandBatch& batch, const BufferRange& in, const engine::Buffer& out, uint32_t planes,
                  uint32_t radius, uint32_t tap_offset) {
    const shared::EdgeBlurPush push{w, h, planes, radius, tap_offset};
    const BufferRange taps(b.taps_buffer);
    batch.dispatch(blur_rows_, {in, taps, BufferRange(b.rows)}, push, groups(uint64_t{planes} * pixels));
    batch.barrier();
    batch.dispatch(blur_cols_, {BufferRange(b.rows), taps, BufferRange(out)}, push, groups(uint64_t{planes} * pixels));
  };
  shared::EdgePatchPush patch_push{w,    h,         params.patch_size, b.stride,    columns, rows,
                                   b.regular_columns, b.regular_rows,  t_count - 1, 0.0f, 0.0f};
  engine::CommandBatch batch(context_, profiler);

  // Submit 1: input check, B_t, D_t, patch scores.
  {
    engine::PassScope pass(batch, "edges/blur");
    batch.fill(BufferRange(b.flags), 0);
    batch.barrier();
    batch.dispatch(check_, {maps, BufferRange(b.flags)}, shared::EdgeCheckPush{t_count * pixels},
                   groups(uint64_t{t_count} * pixels));
    blur(batch, maps, b.blurred, t_count, b.radius, 0);
    batch.barrier();
    batch.dispatch(diff_, {BufferRange(b.blurred), BufferRange(b.diffs)}, shared::EdgeDiffPush{pixels, t_count - 1},
                   groups(uint64_t{t_count - 1} * pixels));
  }
  {
    engine::PassScope pass(batch, "edges/scores");
    batch.barrier();
    batch.dispatch(variance_,
                   {BufferRange(b.diffs), BufferRange(b.origins), BufferRange(b.scores), BufferRange(b.peaks)}, patch_push,
                   engine::linear_groups(device, patches, EDGE_PATCH_WORKGROUP_SIZE));
    batch.barrier();
    to_readback(batch, b.flags, layout.flags, 4);
    to_readback(batch, b.scores, layout.scores, size_t{patches} * 4);
    to_readback(batch, b.peaks, layout.peaks, size_t{patches} * 4);
  }
  batch.submit_and_wait();
  b.readback.invalidate_mapped();
  const uint32_t flags = read_back<uint32_t>(b.readback, layout.flags, 1)[0];
  if (flags & EDGE_CHECK_NONFINITE) fail("an event map holds a non-finite value");
  if (!(flags & EDGE_CHECK_NONZERO)) fail("every event map is all zero (no events in the windows)");
  const std::vector<float> score_values = read_back<float>(b.readback, layout.scores, patches);
  const std::vector<double> scores(score_values.begin(), score_values.end());
  const std::vector<float> peak_values = read_back<float>(b.readback, layout.peaks, patches);
  const std::vector<double> peaks(peak_values.begin(), peak_values.end());
  for (double s : scores)
    if (!std::isfinite(s)) fail("a patch score overflows float (event map values too large)");

  EdgeMapResult r;
  r.size = b.size;
  r.patch_size = params.patch_size;
  r.stride = b.stride;
  r.patch_columns = columns;
  r.patch_rows = rows;
  // Step 4 and the pixel gate on the host with the reference's own functions.
  const PatchThresholds thresholds = patch_thresholds(scores, peaks, params);
  r.tau = thresholds.tau;
  r.noise_floor = thresholds.noise_floor;
  r.pixel_gate = thresholds.pixel_gate;
  for (uint32_t i = 0; i < patches; ++i) {
    const bool edge = scores[i] > r.tau;
    r.patches.push_back({b.x_origins[i % columns], b.y_origins[i / columns], scores[i], peaks[i], edge});
    r.edge_patches += edge ? 1 : 0;
  }

  // Submit 2: M_raw, its normalisation, S.
  patch_push.tau = threshold_float(r.tau);
  patch_push.gate = threshold_float(r.pixel_gate);
  {
    engine::PassScope pass(batch, "edges/raw");
    batch.dispatch(raw_, {BufferRange(b.scores), BufferRange(b.origins), BufferRange(b.raw), BufferRange(b.diffs)},
                   patch_push, groups(pixels));
    batch.barrier();
    reduce_.record(batch, engine::ReduceOp::MaxFloat, BufferRange(b.raw), pixels, BufferRange(b.peak_raw),
                   b.reduce_scratch);
    batch.barrier();
    batch.dispatch(normalise_, {BufferRange(b.raw), BufferRange(b.peak_raw)}, shared::EdgeNormalisePush{pixels},
                   groups(pixels));
    batch.barrier();
    blur(batch, BufferRange(b.raw), b.smoothed, 1, b.radius_post, 2 * b.radius + 1);
    batch.barrier();
    to_readback(batch, b.smoothed, layout.smoothed, size_t{pixels} * 4);
  }
  batch.submit_and_wait();
  b.readback.invalidate_mapped();
  const std::vector<float> smoothed = read_back<float>(b.readback, layout.smoothed, pixels);
  std::vector<double> nonzero;
  for (float v : smoothed)
    if (v > 0.0f) nonzero.push_back(v);
  r.post.threshold = otsu_threshold(nonzero).value_or(0.0);  // the reference's rule, same function

  // Submit 3: kept, closing = erode(dilate(kept)), fill, normalisation of M.
  {
    engine::PassScope pass(batch, "edges/post");
    batch.dispatch(keep_, {BufferRange(b.smoothed), BufferRange(b.kept)},
                   shared::EdgeKeepPush{pixels, threshold_float(r.post.threshold)}, groups(pixels));
    batch.barrier();
    const uint32_t cr = params.closing_radius;
    const engine::Buffer* steps[5] = {&b.kept, &b.mask, &b.support, &b.mask, &b.support};
    for (int i = 0; i < 4; ++i) {
      const engine::ComputePipeline& pipeline = i % 2 == 0 ? morph_rows_ : morph_cols_;
      batch.dispatch(pipeline, {BufferRange(*steps[i]), BufferRange(*steps[i + 1])},
                     shared::EdgeMorphPush{w, h, cr, i < 2 ? 1u : 0u}, groups(pixels));
      batch.barrier();
    }
    batch.dispatch(fill_, {BufferRange(b.smoothed), BufferRange(b.kept), BufferRange(b.support), BufferRange(b.map)},
                   shared::EdgeFillPush{w, h, cr}, groups(pixels));
    batch.barrier();
    const BufferRange peak(b.peak_map);
    reduce_.record(batch, engine::ReduceOp::MaxFloat, BufferRange(b.map), pixels, peak, b.reduce_scratch);
    batch.barrier();
    batch.dispatch(normalise_, {BufferRange(b.map), peak}, shared::EdgeNormalisePush{pixels}, groups(pixels));
    batch.barrier();
    to_readback(batch, b.raw, layout.raw, size_t{pixels} * 4);
    to_readback(batch, b.map, layout.map, size_t{pixels} * 4);
    to_readback(batch, b.kept, layout.kept, size_t{pixels} * 4);
    to_readback(batch, b.support, layout.support, size_t{pixels} * 4);
  }
  batch.submit_and_wait();
  b.readback.invalidate_mapped();
  r.raw = to_scalar_map(b.size, read_back<float>(b.readback, layout.raw, pixels));
  r.post.smoothed = to_scalar_map(b.size, smoothed);
  r.post.kept = to_mask(b.size, read_back<uint32_t>(b.readback, layout.kept, pixels));
  r.post.support = to_mask(b.size, read_back<uint32_t>(b.readback, layout.support, pixels));
  r.post.map = to_scalar_map(b.size, read_back<float>(b.readback, layout.map, pixels));
  r.map = r.post.map;
  return r;
}

}  // namespace e2egs::host
