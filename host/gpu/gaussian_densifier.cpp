#include "host/gpu/gaussian_densifier.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace e2egs::host {

using engine::BufferRange;

namespace {
// Readback layout: the counters, then the last source's scanned offset and final decision.
constexpr uint32_t kReadbackLastOffset = OPTIM_COUNTERS;
constexpr uint32_t kReadbackLastDecision = OPTIM_COUNTERS + 1;
constexpr uint32_t kReadbackWords = OPTIM_COUNTERS + 2;

float log_limit(double fraction, double extent) {
  if (std::isinf(fraction)) return std::numeric_limits<float>::infinity();
  return static_cast<float>(std::log(fraction * extent));
}

shared::DensifyPush make_push(const GaussianModel& model, const DensifySettings& s, uint32_t step, uint64_t seed) {
  if (!(s.scene_extent > 0.0f) || !std::isfinite(s.scene_extent))
    throw engine::EngineError(fmt::format("densify: scene extent must be positive and finite, got {}", s.scene_extent));
  if (!(s.min_opacity >= 0.0f && s.min_opacity < 1.0f))
    throw engine::EngineError(fmt::format("densify: min opacity must lie in [0, 1), got {}", s.min_opacity));
  if (!(s.percent_dense > 0.0f) || !std::isfinite(s.percent_dense))
    throw engine::EngineError(fmt::format("densify: percent_dense must be positive and finite, got {}", s.percent_dense));
  if (!(s.max_world_scale_fraction > 0.0f))
    throw engine::EngineError(
        fmt::format("densify: max world scale fraction must be positive (infinity disables), got {}",
                    s.max_world_scale_fraction));
  if (!(s.gradient_threshold > 0.0f) || !std::isfinite(s.gradient_threshold))
    throw engine::EngineError(
        fmt::format("densify: gradient threshold must be positive and finite, got {}", s.gradient_threshold));
  const double extent = s.scene_extent, o = s.min_opacity;
  shared::DensifyPush p{};
  p.count = model.count();
  // The growth budget is capacity - survivors: never below the count, so that it cannot underflow.
  p.capacity = s.max_count == 0 ? model.capacity() : std::max(model.count(), std::min(model.capacity(), s.max_count));
  p.gradient_threshold = s.gradient_threshold;
  p.prune_opacity_logit = o > 0.0 ? static_cast<float>(std::log(o / (1.0 - o))) : -std::numeric_limits<float>::infinity();
  p.clone_log_scale = log_limit(s.percent_dense, extent);
  p.max_world_log_scale = log_limit(s.max_world_scale_fraction, extent);
  p.max_screen_radius = s.max_screen_radius;
  p.split_log_scale_shrink = static_cast<float>(std::log(1.6));
  p.seed_lo = static_cast<uint32_t>(seed);
  p.seed_hi = static_cast<uint32_t>(seed >> 32);
  p.step = step;
  return p;
}
}  // namespace

Densifier::Densifier(engine::PipelineCache& cache, uint32_t max_capacity)
    : context_(cache.context()),
      max_capacity_(max_capacity),
      scan_(cache),
      classify_(cache.get({"optim/densify_classify", 5, sizeof(shared::DensifyPush)})),
      resolve_(cache.get({"optim/densify_resolve", 4, sizeof(shared::DensifyPush)})),
      scatter_(cache.get({"optim/densify_scatter", 8, sizeof(shared::DensifyPush)})),
      decisions_(engine::device_buffer<uint32_t>(context_, max_capacity, "densify decisions")),
      grow_ranks_(engine::device_buffer<uint32_t>(context_, max_capacity, "densify growth ranks")),
      offsets_(engine::device_buffer<uint32_t>(context_, max_capacity, "densify output offsets")),
      counters_(engine::device_buffer<uint32_t>(context_, OPTIM_COUNTERS, "densify counters")),
      readback_(context_, kReadbackWords * sizeof(uint32_t), engine::MemoryUsage::Readback, "densify readback"),
      scan_scratch_(context_, max_capacity) {}

DensifyResult Densifier::run(GaussianModel& model, const DensifySettings& settings, uint32_t step, uint64_t seed,
                             engine::Profiler* profiler) {
  if (model.capacity() > max_capacity_)
    throw engine::EngineError(fmt::format("densify: a model of capacity {} needs a densifier of at least that, got {}",
                                          model.capacity(), max_capacity_));
  const shared::DensifyPush p = make_push(model, settings, step, seed);
  const uint32_t count = p.count;
  engine::CommandBatch batch(context_, profiler);
  if (count == 0) {
    batch.fill(BufferRange(model.stats()), 0);
    batch.submit_and_wait();
    return {};
  }
  const engine::Groups groups = engine::linear_groups(context_.info(), count, OPTIM_WORKGROUP_SIZE);
  {
    engine::PassScope pass(batch, "densify classify");
    batch.fill(BufferRange(counters_), 0);
    batch.barrier();
    batch.dispatch(classify_,
                   {BufferRange(model.params()), BufferRange(model.stats()), BufferRange(decisions_),
                    BufferRange(grow_ranks_), BufferRange(counters_)},
                   p, groups);
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "densify resolve + scan");
    scan_.record(batch, grow_ranks_, grow_ranks_, count, scan_scratch_);
    batch.barrier();
    batch.dispatch(resolve_, {BufferRange(decisions_), BufferRange(grow_ranks_), BufferRange(offsets_), BufferRange(counters_)},
                   p, groups);
    batch.barrier();
    scan_.record(batch, offsets_, offsets_, count, scan_scratch_);
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "densify scatter");
    batch.dispatch(scatter_,
                   {BufferRange(decisions_), BufferRange(offsets_), BufferRange(model.params()),
                    BufferRange(model.first_moments()), BufferRange(model.second_moments()),
                    BufferRange(model.spare_params()), BufferRange(model.spare_first_moments()),
                    BufferRange(model.spare_second_moments())},
                   p, groups);
    batch.barrier();
    const VkDeviceSize last = VkDeviceSize{count - 1} * sizeof(uint32_t);
    batch.copy(BufferRange(counters_), BufferRange(readback_, 0, OPTIM_COUNTERS * sizeof(uint32_t)));
    batch.copy(BufferRange(offsets_, last, 4), BufferRange(readback_, kReadbackLastOffset * 4, 4));
    batch.copy(BufferRange(decisions_, last, 4), BufferRange(readback_, kReadbackLastDecision * 4, 4));
    batch.fill(BufferRange(model.stats()), 0);
    batch.fill(BufferRange(model.gradients()), 0);
  }
  batch.submit_and_wait();

  readback_.invalidate_mapped();
  uint32_t words[kReadbackWords];
  std::memcpy(words, readback_.mapped(), sizeof words);
  DensifyResult r;
  r.pruned = words[OPTIM_COUNTER_PRUNED];
  r.cloned = words[OPTIM_COUNTER_CLONED];
  r.split = words[OPTIM_COUNTER_SPLIT];
  r.denied = words[OPTIM_COUNTER_DENIED];
  r.count = words[kReadbackLastOffset] + OPTIM_OUTPUTS_OF(words[kReadbackLastDecision]);
  // Two independent tallies of one result: a mismatch is a kernel bug, not bad input.
  if (r.count != count - r.pruned + r.cloned + r.split || r.count > model.capacity())
    throw engine::EngineError(fmt::format(
        "densify: inconsistent result ({} written; from {}: {} pruned, {} cloned, {} split; capacity {})", r.count,
        count, r.pruned, r.cloned, r.split, model.capacity()));
  model.swap_in_spare(r.count);
  return r;
}

}  // namespace e2egs::host
