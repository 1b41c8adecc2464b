#include "engine/primitives/scan.hpp"

#include "engine/error.hpp"
#include "shaders/primitives/scan_shared.h"

#include <fmt/format.h>

namespace e2egs::engine {
namespace {
uint32_t blocks_for(uint32_t count) { return (count + SCAN_BLOCK_ELEMENTS - 1) / SCAN_BLOCK_ELEMENTS; }
}  // namespace

Scan::Scratch::Scratch(const Context& context, uint32_t max_count) : capacity_(max_count) {
  uint32_t count = max_count;
  do {
    const uint32_t blocks = std::max(1u, blocks_for(count));
    levels_.push_back(device_buffer<uint32_t>(context, blocks, fmt::format("scan block sums L{}", levels_.size())));
    count = blocks;
  } while (count > 1);
}

Scan::Scan(PipelineCache& cache)
    : blocks_(cache.get({"primitives/scan_blocks", 3, sizeof(shared::ScanPush)})),
      add_(cache.get({"primitives/scan_add", 2, sizeof(shared::ScanPush)})) {}

void Scan::record(CommandBatch& batch, const BufferRange& in, const BufferRange& out, uint32_t count,
                  Scratch& scratch) const {
  if (count == 0) return;
  if (count > scratch.capacity())
    throw EngineError(fmt::format("scan of {} elements with scratch for {}", count, scratch.capacity()));
  record_level(batch, in, out, count, scratch, 0);
}

void Scan::record_level(CommandBatch& batch, const BufferRange& in, const BufferRange& out, uint32_t count,
                        Scratch& scratch, size_t level) const {
  const shared::ScanPush push{count, blocks_for(count)};
  const Groups groups = linear_groups(batch.context().info(), push.block_count, 1);
  const BufferRange sums(scratch.levels_.at(level));
  batch.dispatch(blocks_, {in, out, sums}, push, groups);
  if (push.block_count == 1) return;
  batch.barrier();
  record_level(batch, sums, sums, push.block_count, scratch, level + 1);
  batch.barrier();
  batch.dispatch(add_, {out, sums}, push, groups);
}

}  // namespace e2egs::engine
