#include "host/gpu/splat_backward.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>

namespace e2egs::host {

using engine::BufferRange;

namespace {

const char* rasterize_backward_shader(GradientAccumulation accumulation) {
  switch (accumulation) {
    case GradientAccumulation::EntrySlots: return "splat/rasterize_backward";
    case GradientAccumulation::FloatAtomics: return "splat/rasterize_backward_atomic";
    case GradientAccumulation::CompareAndSwap: return "splat/rasterize_backward_cas";
  }
  return "";
}

uint32_t subgroups_of(const engine::Context& context, uint32_t tile_size, uint32_t pixels_per_invocation) {
  return std::max(1u, tile_size * tile_size / pixels_per_invocation / context.info().subgroup_size);
}

// Shared memory of rasterize_backward: two vec4 and one uint per staged entry (a tile's pixels
// of them), the per-subgroup partial sums, one uint.
uint32_t rasterize_backward_shared_bytes(uint32_t tile_size, uint32_t subgroups) {
  return tile_size * tile_size * (2 * 16 + 4) + subgroups * SPLAT_BACKWARD_CHUNK * SPLAT_GRAD2D_FLOATS * 4 + 4;
}

GradientAccumulation checked(const engine::Context& context, uint32_t tile_size, GradientAccumulation accumulation,
                             const SplatBackwardKernel& kernel) {
  if (accumulation == GradientAccumulation::FloatAtomics && !context.float_atomics())
    throw engine::EngineError(fmt::format("splat backward: float atomic accumulation needs shaderBufferFloat32AtomicAdd, "
                                          "which {} does not offer (use the compare-and-swap or entry-slot modes)",
                                          context.info().name));
  const uint32_t pixels = backward_pixels_per_invocation(context, kernel, tile_size);
  const uint32_t subgroups = subgroups_of(context, tile_size, pixels);
  const uint32_t bytes = rasterize_backward_shared_bytes(tile_size, subgroups);
  if (bytes > context.info().max_shared_memory_bytes)
    throw engine::EngineError(fmt::format("splat backward: needs {} bytes of workgroup shared memory ({} subgroups of {}), "
                                          "{} offers {}",
                                          bytes, subgroups, context.info().subgroup_size, context.info().name,
                                          context.info().max_shared_memory_bytes));
  return accumulation;
}

std::array<engine::SpecConstant, 5> rasterize_constants(const engine::Context& context, uint32_t tile_size,
                                                        const SplatBackwardKernel& kernel) {
  const uint32_t pixels = backward_pixels_per_invocation(context, kernel, tile_size);
  return {engine::SpecConstant{0, subgroups_of(context, tile_size, pixels)},
          engine::SpecConstant{1, kernel.sums == SubgroupSums::Butterfly ? uint32_t{SPLAT_SUBGROUP_SUMS_BUTTERFLY}
                                                                          : uint32_t{SPLAT_SUBGROUP_SUMS_PER_COMPONENT}},
          engine::SpecConstant{2, pixels}, engine::SpecConstant{3, tile_size * tile_size / pixels},
          engine::SpecConstant{SPLAT_TILE_CONSTANT_ID, tile_size}};
}

std::array<engine::SpecConstant, 1> accumulation_constants(GradientAccumulation accumulation) {
  const uint32_t mode = accumulation == GradientAccumulation::EntrySlots ? SPLAT_ACCUMULATE_ENTRY_SLOTS
                                                                         : SPLAT_ACCUMULATE_PER_GAUSSIAN;
  return {engine::SpecConstant{0, mode}};
}

}  // namespace

uint32_t backward_pixels_per_invocation(const engine::DeviceInfo& device, const SplatBackwardKernel& kernel,
                                        uint32_t tile_size) {
  const uint32_t pixels = tile_size * tile_size;
  const uint32_t lanes = std::max(1u, device.subgroup_size);
  uint32_t p = kernel.pixels_per_invocation;
  if (p == 0) {
    p = device.type == VK_PHYSICAL_DEVICE_TYPE_CPU ? std::clamp(pixels / lanes, 1u, tile_size) : 1u;
  } else if (p > tile_size || (p & (p - 1)) != 0) {
    throw engine::EngineError(fmt::format("splat backward: {} pixels per invocation (a power of two up to the tile's {})",
                                          p, tile_size));
  }
  if ((pixels / p) % lanes != 0)
    throw engine::EngineError(fmt::format("splat backward: {} pixels per invocation leave {} invocations a tile of {} px, "
                                          "not whole subgroups of {} lanes on {}",
                                          p, pixels / p, tile_size, lanes, device.name));
  return p;
}

GradientAccumulation atomic_accumulation(const engine::Context& context) {
  return context.float_atomics() ? GradientAccumulation::FloatAtomics : GradientAccumulation::CompareAndSwap;
}

const char* to_string(GradientAccumulation accumulation) {
  switch (accumulation) {
    case GradientAccumulation::EntrySlots: return "entry-slots";
    case GradientAccumulation::FloatAtomics: return "float-atomics";
    case GradientAccumulation::CompareAndSwap: return "compare-and-swap";
  }
  return "?";
}

SplatBackward::SplatBackward(const engine::Context& context, engine::PipelineCache& cache, uint32_t max_gaussians,
                             uint32_t tile_size, GradientAccumulation accumulation, const SplatBackwardKernel& kernel)
    : context_(context),
      max_gaussians_(max_gaussians),
      tile_size_(splat_tile_size(context, tile_size)),
      accumulation_(checked(context, tile_size_, accumulation, kernel)),
      rasterize_backward_(cache.get({rasterize_backward_shader(accumulation), 7, sizeof(shared::SplatBackwardPush)},
                                    rasterize_constants(context, tile_size_, kernel))),
      project_backward_(cache.get({"splat/project_backward", 7, sizeof(shared::SplatBackwardPush)},
                                  accumulation_constants(accumulation))),
      pose_reduce_(cache.get({"splat/pose_reduce", 2, sizeof(shared::PoseReducePush)})),
      pose_terms_(engine::device_buffer<float>(context, size_t{6} * max_gaussians, "splat pose terms")) {
  if (accumulation != GradientAccumulation::EntrySlots) {
    gradients_2d_ = engine::device_buffer<float>(context, size_t{SPLAT_GRAD2D_FLOATS} * max_gaussians, "splat 2D gradients");
  }
}

void SplatBackward::reserve(const SplatFrame& frame) {
  if (accumulation_ != GradientAccumulation::EntrySlots) return;
  const uint32_t needed = std::max(1u, frame.intersection_count());
  if (needed <= gradient_slots_) return;
  const uint32_t slots = std::max(needed, gradient_slots_ + gradient_slots_ / 2);
  gradients_2d_ = engine::device_buffer<float>(context_, size_t{SPLAT_GRAD2D_FLOATS} * slots, "splat entry gradients");
  gradient_slots_ = slots;
}

void SplatBackward::record(engine::CommandBatch& batch, const SplatFrame& frame, const engine::Buffer& gaussians,
                           const BufferRange& pixel_gradients, uint32_t planes, const SplatBackwardTargets& targets) {
  const uint32_t count = frame.gaussian_count();
  if (count > max_gaussians_)
    throw engine::EngineError(fmt::format("splat backward: {} Gaussians, capacity {}", count, max_gaussians_));
  if (accumulation_ == GradientAccumulation::EntrySlots && frame.intersection_count() > gradient_slots_)
    throw engine::EngineError("splat backward: reserve() the frame before recording its backward");
  if (targets.pose_gradients == nullptr) throw engine::EngineError("splat backward: no pose gradient buffer");
  if (frame.tiles().size != tile_size_)
    throw engine::EngineError(fmt::format("splat backward: built for tiles of {} px, the frame's are {} px", tile_size_,
                                          frame.tiles().size));
  const BufferRange pose_range(*targets.pose_gradients, VkDeviceSize{targets.pose_offset} * 4, 6 * 4);
  if (count == 0) {
    batch.fill(pose_range, 0);
    batch.barrier();
    return;
  }
  shared::SplatBackwardPush push{};
  push.camera = frame.push();
  push.pixel_gradient_planes = planes;

  engine::PassScope pass(batch, "splat backward");
  batch.fill(BufferRange(gradients_2d_), 0);
  batch.barrier();
  batch.dispatch(rasterize_backward_,
                 {BufferRange(frame.projected_), BufferRange(frame.ranges_), BufferRange(frame.entry_ids_),
                  BufferRange(frame.entry_gaussians_), BufferRange(frame.image_), pixel_gradients,
                  BufferRange(gradients_2d_)},
                 push, engine::Groups{frame.tiles().x, frame.tiles().y, 1});
  batch.barrier();
  batch.dispatch(project_backward_,
                 {BufferRange(gaussians), BufferRange(frame.projected_), BufferRange(frame.entry_begin_),
                  BufferRange(gradients_2d_), targets.param_gradients, targets.mean2d_gradients,
                  BufferRange(pose_terms_)},
                 push, engine::linear_groups(context_.info(), count, SPLAT_WORKGROUP_SIZE));
  batch.barrier();
  shared::PoseReducePush reduce{};
  reduce.gaussian_count = count;
  reduce.out_offset = targets.pose_offset;
  batch.dispatch(pose_reduce_, {BufferRange(pose_terms_), BufferRange(*targets.pose_gradients)}, reduce,
                 engine::Groups{6, 1, 1});
  batch.barrier();
}

}  // namespace e2egs::host
