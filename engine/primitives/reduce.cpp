#include "engine/primitives/reduce.hpp"

#include "shaders/primitives/reduce_shared.h"

#include <algorithm>

namespace e2egs::engine {

Reduce::Scratch::Scratch(const Context& context)
    : partials_(device_buffer<uint32_t>(context, REDUCE_MAX_GROUPS, "reduce partials")) {}

Reduce::Reduce(PipelineCache& cache) : cache_(cache) {}

void Reduce::record(CommandBatch& batch, ReduceOp op, const BufferRange& input, uint32_t count,
                    const BufferRange& result, Scratch& scratch) const {
  const SpecConstant constants[] = {{0, static_cast<uint32_t>(op)}};
  const ComputePipeline& pipeline = cache_.get({"primitives/reduce", 2, sizeof(shared::ReducePush)}, constants);
  constexpr uint32_t per_group = REDUCE_WORKGROUP_SIZE * REDUCE_ITEMS_PER_THREAD;
  const uint32_t groups = std::clamp<uint32_t>((count + per_group - 1) / per_group, 1, REDUCE_MAX_GROUPS);
  if (groups == 1) {
    batch.dispatch(pipeline, {input, result}, shared::ReducePush{count, 0}, Groups{1, 1, 1});
    return;
  }
  const BufferRange partials(scratch.partials_);
  batch.dispatch(pipeline, {input, partials}, shared::ReducePush{count, 0}, Groups{groups, 1, 1});
  batch.barrier();
  batch.dispatch(pipeline, {partials, result}, shared::ReducePush{groups, 0}, Groups{1, 1, 1});
}

}  // namespace e2egs::engine
