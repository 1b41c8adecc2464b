#include "host/gpu/event_loss.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace e2egs::host {

using engine::BufferRange;

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("event loss (GPU): " + what); }

// Vulkan caps minStorageBufferOffsetAlignment at 256, so a binding that starts at a multiple of
// 256 is valid on every device; the kernels add the rest as an element offset.
constexpr VkDeviceSize kBindAlignment = 256;

struct Bound {
  BufferRange range;
  uint32_t element = 0;
};

Bound bind(const BufferRange& r, VkDeviceSize bytes, VkDeviceSize element_bytes) {
  Bound b;
  b.range.buffer = r.buffer;
  b.range.offset = r.offset / kBindAlignment * kBindAlignment;
  b.range.size = r.offset - b.range.offset + bytes;
  b.element = static_cast<uint32_t>((r.offset - b.range.offset) / element_bytes);
  return b;
}

void check_range(const BufferRange& r, VkDeviceSize bytes, VkDeviceSize alignment, const char* name,
                 const engine::DeviceInfo& device) {
  if (r.buffer == VK_NULL_HANDLE) fail(fmt::format("{} has no buffer", name));
  if (r.size == VK_WHOLE_SIZE) fail(fmt::format("{} needs an explicit size (VK_WHOLE_SIZE given)", name));
  if (r.offset % alignment != 0)
    fail(fmt::format("{} starts at byte {}, not a multiple of {}", name, r.offset, alignment));
  if (r.size < bytes) fail(fmt::format("{} holds {} bytes, needs {}", name, r.size, bytes));
  if (r.offset % kBindAlignment + bytes > device.max_storage_buffer_range)
    fail(fmt::format("{} exceeds the device's storage-buffer range ({} bytes)", name, device.max_storage_buffer_range));
}

struct Named {
  BufferRange range;  // the bytes actually read or written
  const char* name;
};

bool overlaps(const BufferRange& a, const BufferRange& b) {
  return a.buffer == b.buffer && a.offset < b.offset + b.size && b.offset < a.offset + a.size;
}

void check_finite(float v, const char* name) {
  if (!std::isfinite(v)) fail(fmt::format("{} is not finite ({})", name, v));
}

// The float K with (v < K) == (255 v < 20) for every float v, 255 v taken exactly, as the
// double oracle takes it. A correctly rounded float product 255 v happens to give the same
// decisions, but a fused or reassociated one need not; comparing v with K leaves nothing to chance.
float linlog_knee() {
  float k = static_cast<float>(LOSS_LINLOG_KNEE / 255.0);
  while (255.0 * static_cast<double>(k) < LOSS_LINLOG_KNEE) k = std::nextafter(k, std::numeric_limits<float>::infinity());
  while (255.0 * static_cast<double>(std::nextafter(k, 0.0f)) >= LOSS_LINLOG_KNEE) k = std::nextafter(k, 0.0f);
  return k;
}

shared::LossTransform transform_push(const EventLossSettings& s) {
  shared::LossTransform t{};
  t.log_mode = static_cast<uint32_t>(s.transform);
  static const float knee = linlog_knee();
  t.knee = knee;
  t.epsilon = s.log_epsilon;
  // The oracle's window, normalised in double and rounded once.
  double taps[LOSS_SSIM_TAPS], sum = 0.0;
  for (int k = -LOSS_SSIM_RADIUS; k <= LOSS_SSIM_RADIUS; ++k) {
    taps[k + LOSS_SSIM_RADIUS] = std::exp(-(k * k) / (2.0 * 1.5 * 1.5));
    sum += taps[k + LOSS_SSIM_RADIUS];
  }
  for (int k = 0; k < LOSS_SSIM_TAPS; ++k) t.taps[k] = static_cast<float>(taps[k] / sum);
  return t;
}

// kappa of the blurred L2 term: 1 / sum(taps^2), the inverse of the 1D blur's energy gain, so that a
// line one pixel wide and much longer than the window keeps its L2 when blurred.
float blur_gain(const shared::LossTransform& t) {
  double energy = 0.0;
  for (float tap : t.taps) energy += double(tap) * tap;
  return static_cast<float>(1.0 / energy);
}

// How the blurred channels carry SSIM's partials and the blurred L2's (loss_shared.h): backward
// scales them by lambda, so the L2's must be pre-scaled by (1 - lambda) / lambda; at lambda = 0
// SSIM's drop out and the scale is 1.
struct BlurredChannels {
  float ssim_partials, blurred_partials, backward_scale;
};
BlurredChannels blurred_channels(const EventLossSettings& s) {
  if (s.lambda == 0.0f) return {0.0f, 1.0f, 1.0f};
  return {1.0f, (1.0f - s.lambda) / s.lambda, s.lambda};
}

VkDeviceSize plane_bytes(uint32_t w, uint32_t h) { return VkDeviceSize{w} * h * sizeof(float); }

constexpr VkDeviceSize result_bytes = sizeof(shared::LossResult);
bool uses_alpha(const EventLossSettings& s) { return s.alpha_threshold > 0.0f; }
bool uses_edges(const EventLossSettings& s) { return s.beta != 0.0f; }
bool has_gradients(const EventLossOutputs& out) {
  return out.grad_intensity0.buffer != VK_NULL_HANDLE || out.grad_intensity1.buffer != VK_NULL_HANDLE;
}

// Every rule record() enforces, before anything is recorded.
void check_evaluation(const EventLossInputs& in, const EventLossOutputs& out, const EventLossSettings& s, uint32_t slot,
                      float gradient_weight, VkDeviceSize bytes, const engine::DeviceInfo& device) {
  check_finite(s.beta, "beta");
  check_finite(s.lambda, "lambda");
  check_finite(s.blur_share, "blur_share");
  check_finite(s.alpha_threshold, "alpha_threshold");
  check_finite(s.log_epsilon, "log_epsilon");
  check_finite(gradient_weight, "gradient weight");
  if (s.transform != IntensityTransform::LinLog && s.transform != IntensityTransform::Log)
    fail(fmt::format("unknown intensity transform {}", static_cast<uint32_t>(s.transform)));

  const bool use_alpha = uses_alpha(s), use_edges = uses_edges(s), backward = has_gradients(out);
  check_range(in.intensity0, bytes, 4, "intensity I0", device);
  check_range(in.intensity1, bytes, 4, "intensity I1", device);
  check_range(in.events, bytes, 4, "event map E", device);
  if (use_alpha) check_range(in.alpha0, bytes, 4, "alpha of I0 (alpha_threshold > 0)", device);
  if (use_alpha) check_range(in.alpha1, bytes, 4, "alpha of I1 (alpha_threshold > 0)", device);
  if (use_edges) check_range(in.edges, bytes, 4, "edge map M (beta != 0)", device);
  check_range(out.results, result_bytes * (VkDeviceSize{slot} + 1), result_bytes,
              fmt::format("results (slot {})", slot).c_str(), device);
  if (backward) {
    check_range(out.grad_intensity0, bytes, 4, "gradient dL/dI0", device);
    check_range(out.grad_intensity1, bytes, 4, "gradient dL/dI1", device);
  }

  // Writes must not alias anything the same evaluation reads or writes.
  auto used = [](BufferRange r, VkDeviceSize n) {
    r.size = n;
    return r;
  };
  std::vector<Named> reads = {{used(in.intensity0, bytes), "intensity I0"},
                              {used(in.intensity1, bytes), "intensity I1"},
                              {used(in.events, bytes), "event map E"}};
  if (use_alpha) reads.push_back({used(in.alpha0, bytes), "alpha of I0"});
  if (use_alpha) reads.push_back({used(in.alpha1, bytes), "alpha of I1"});
  if (use_edges) reads.push_back({used(in.edges, bytes), "edge map M"});
  BufferRange result_slot = out.results;
  result_slot.offset += result_bytes * slot;
  result_slot.size = result_bytes;
  std::vector<Named> writes = {{result_slot, "results slot"}};
  if (backward) writes.push_back({used(out.grad_intensity0, bytes), "gradient dL/dI0"});
  if (backward) writes.push_back({used(out.grad_intensity1, bytes), "gradient dL/dI1"});
  for (size_t i = 0; i < writes.size(); ++i) {
    for (const Named& r : reads)
      if (overlaps(writes[i].range, r.range)) fail(fmt::format("{} overlaps {}", writes[i].name, r.name));
    for (size_t j = 0; j < i; ++j)
      if (overlaps(writes[i].range, writes[j].range)) fail(fmt::format("{} overlaps {}", writes[i].name, writes[j].name));
  }
}

}  // namespace

EventLoss::EventLoss(const engine::Context& context, engine::PipelineCache& cache, uint32_t width, uint32_t height)
    : context_(context),
      width_(width),
      height_(height),
      tiles_x_((width + LOSS_TILE - 1) / LOSS_TILE),
      tiles_y_((height + LOSS_TILE - 1) / LOSS_TILE),
      forward_(cache.get({"loss/forward", 8, sizeof(shared::LossForwardPush)})),
      finalize_(cache.get({"loss/finalize", 2, sizeof(shared::LossFinalizePush)})),
      backward_(cache.get({"loss/backward", 8, sizeof(shared::LossBackwardPush)})) {
  if (width == 0 || height == 0) fail(fmt::format("image size {}x{} is empty", width, height));
  const VkDeviceSize terms =
      LOSS_TERM_COMPONENTS * sizeof(float) * (VkDeviceSize{width} * height + VkDeviceSize{tiles_x_} * tiles_y_);
  if (terms > context.info().max_storage_buffer_range)
    fail(fmt::format("{}x{} needs {} bytes of scratch, more than the device's storage-buffer range {}", width, height,
                     terms, context.info().max_storage_buffer_range));
  const auto& limits = context.info().max_workgroup_count;
  if (tiles_x_ > limits[0] || tiles_y_ > limits[1])
    fail(fmt::format("{}x{} needs {}x{} workgroups, beyond the device's limit", width, height, tiles_x_, tiles_y_));
  pixels_ = engine::device_buffer<float>(context, LOSS_PIXEL_COMPONENTS * pixels(), "loss E_hat and mask");
  terms_ = engine::Buffer(context, terms, engine::MemoryUsage::Device, "loss terms and tile sums");
}

std::vector<float> EventLoss::download_pixel_component(uint32_t component) const {
  const std::vector<float> all = engine::download<float>(context_, pixels_, LOSS_PIXEL_COMPONENTS * pixels());
  std::vector<float> out(pixels());
  for (size_t i = 0; i < out.size(); ++i) out[i] = all[LOSS_PIXEL_COMPONENTS * i + component];
  return out;
}

std::vector<float> EventLoss::download_events_hat() const { return download_pixel_component(0); }
std::vector<float> EventLoss::download_mask() const { return download_pixel_component(1); }

void EventLoss::record(engine::CommandBatch& batch, const EventLossInputs& in, const EventLossOutputs& out,
                       const EventLossSettings& s, uint32_t slot, float gradient_weight) {
  const VkDeviceSize bytes = plane_bytes(width_, height_);
  check_evaluation(in, out, s, slot, gradient_weight, bytes, context_.info());
  const bool use_alpha = uses_alpha(s), use_edges = uses_edges(s), backward = has_gradients(out);
  const Bound i0 = bind(in.intensity0, bytes, 4), i1 = bind(in.intensity1, bytes, 4);
  const Bound events = bind(in.events, bytes, 4);
  // Unused inputs bind a buffer the kernel never reads, because every binding needs one.
  const Bound a0 = use_alpha ? bind(in.alpha0, bytes, 4) : i0, a1 = use_alpha ? bind(in.alpha1, bytes, 4) : i1;
  const Bound edges = use_edges ? bind(in.edges, bytes, 4) : events;
  const Bound results = bind(out.results, result_bytes * (VkDeviceSize{slot} + 1), result_bytes);
  const uint32_t result_index = results.element + slot;
  const shared::LossTransform transform = transform_push(s);
  const BlurredChannels channels = blurred_channels(s);
  const BufferRange pixel_scratch(pixels_), terms(terms_);
  const engine::Groups tiles{tiles_x_, tiles_y_, 1};

  {
    engine::PassScope pass(batch, "loss forward");
    batch.barrier();
    // Any border of half the image or more counts nothing; the clamp keeps int(border) positive.
    const uint32_t border = std::min(s.border, std::max(width_, height_));
    const shared::LossForwardPush push{width_,    height_,    tiles_x_,   border,        s.alpha_threshold,
                                       s.beta,    i0.element, i1.element, a0.element,    a1.element,
                                       events.element, edges.element, transform, s.blur_share,
                                       blur_gain(transform), channels.ssim_partials, channels.blurred_partials};
    batch.dispatch(forward_,
                   {i0.range, i1.range, a0.range, a1.range, events.range, edges.range, pixel_scratch, terms}, push,
                   tiles);
    batch.barrier();
    const shared::LossFinalizePush finalize{width_ * height_, tiles_x_ * tiles_y_, result_index, s.lambda};
    batch.dispatch(finalize_, {terms, results.range}, finalize, engine::Groups{1, 1, 1});
    batch.barrier();
  }
  if (!backward) return;
  {
    engine::PassScope pass(batch, "loss backward");
    const Bound g0 = bind(out.grad_intensity0, bytes, 4), g1 = bind(out.grad_intensity1, bytes, 4);
    const shared::LossBackwardPush push{width_,     height_,        s.lambda,   gradient_weight, result_index,
                                        i0.element, i1.element,     events.element, g0.element,  g1.element,
                                        transform,  channels.backward_scale};
    batch.dispatch(backward_,
                   {terms, pixel_scratch, events.range, i0.range, i1.range, results.range, g0.range, g1.range}, push,
                   tiles);
    batch.barrier();
  }
}

std::vector<shared::LossResult> download_loss_results(const engine::Context& context, const engine::Buffer& results,
                                                      uint32_t count, VkDeviceSize byte_offset) {
  return engine::download<shared::LossResult>(context, results, count, byte_offset);
}

}  // namespace e2egs::host
