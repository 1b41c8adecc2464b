#include "engine/primitives/radix_sort.hpp"

#include "engine/error.hpp"
#include "shaders/primitives/radix_sort_shared.h"

#include <fmt/format.h>

namespace e2egs::engine {
static_assert(RADIX_SMALL_MAX_ELEMENTS <= 65535, "radix_sort_small packs its digit counts in 16 bits");
static_assert(RADIX_TILE_ELEMENTS <= RADIX_SMALL_MAX_ELEMENTS);

namespace {
uint32_t tiles_for(uint32_t count) { return (count + RADIX_TILE_ELEMENTS - 1) / RADIX_TILE_ELEMENTS; }
}  // namespace

RadixSort::Scratch::Scratch(const Context& context, uint32_t max_count)
    : keys_(device_buffer<uint32_t>(context, max_count, "radix keys ping-pong")),
      values_(device_buffer<uint32_t>(context, max_count, "radix values ping-pong")),
      histogram_(device_buffer<uint32_t>(context, size_t{RADIX_BINS} * std::max(1u, tiles_for(max_count)),
                                         "radix histogram")),
      scan_(context, RADIX_BINS * std::max(1u, tiles_for(max_count))),
      capacity_(max_count) {}

RadixSort::RadixSort(PipelineCache& cache)
    : scan_(cache),
      histogram_(cache.get({"primitives/radix_histogram", 2, sizeof(shared::RadixPush)})),
      scatter_(cache.get({"primitives/radix_scatter", 5, sizeof(shared::RadixPush)})),
      small_(cache.get({"primitives/radix_sort_small", 4, sizeof(shared::RadixSmallPush)})),
      small_limit_(cache.context().info().type == VK_PHYSICAL_DEVICE_TYPE_CPU ? RADIX_SMALL_MAX_ELEMENTS
                                                                                : RADIX_TILE_ELEMENTS) {}

uint32_t RadixSort::passes(uint32_t key_bits) { return (key_bits + RADIX_DIGIT_BITS - 1) / RADIX_DIGIT_BITS; }

namespace {
void check_sort(uint32_t count, uint32_t key_bits, const RadixSort::Scratch& scratch) {
  if (key_bits == 0 || key_bits > 32) throw EngineError(fmt::format("radix sort key bits {} not in 1..32", key_bits));
  if (count > scratch.capacity())
    throw EngineError(fmt::format("radix sort of {} pairs with scratch for {}", count, scratch.capacity()));
}
}  // namespace

void RadixSort::record(CommandBatch& batch, const BufferRange& keys, const BufferRange& values, uint32_t count,
                       uint32_t key_bits, Scratch& scratch) const {
  check_sort(count, key_bits, scratch);
  if (count <= 1) return;
  if (count > small_sort_limit()) {
    record_tiled(batch, keys, values, count, key_bits, scratch);
    return;
  }
  const VkDeviceSize bytes = VkDeviceSize{count} * sizeof(uint32_t);
  const shared::RadixSmallPush push{count, key_bits, passes(key_bits)};
  batch.dispatch(small_, {keys, values, BufferRange(scratch.keys_, 0, bytes), BufferRange(scratch.values_, 0, bytes)},
                 push, Groups{1, 1, 1});
  batch.barrier();
}

void RadixSort::record_tiled(CommandBatch& batch, const BufferRange& keys, const BufferRange& values, uint32_t count,
                             uint32_t key_bits, Scratch& scratch) const {
  check_sort(count, key_bits, scratch);
  if (count <= 1) return;

  const uint32_t tiles = tiles_for(count);
  const Groups groups = linear_groups(batch.context().info(), tiles, 1);
  const BufferRange histogram(scratch.histogram_, 0, VkDeviceSize{RADIX_BINS} * tiles * sizeof(uint32_t));
  const VkDeviceSize bytes = VkDeviceSize{count} * sizeof(uint32_t);
  BufferRange src_keys = keys, src_values = values;
  BufferRange dst_keys(scratch.keys_, 0, bytes), dst_values(scratch.values_, 0, bytes);

  const uint32_t pass_count = passes(key_bits);
  for (uint32_t pass = 0; pass < pass_count; ++pass) {
    const uint32_t shift = pass * RADIX_DIGIT_BITS;
    const uint32_t bits = std::min<uint32_t>(RADIX_DIGIT_BITS, key_bits - shift);
    const shared::RadixPush push{count, tiles, shift, (1u << bits) - 1u};
    batch.dispatch(histogram_, {src_keys, histogram}, push, groups);
    batch.barrier();
    scan_.record(batch, histogram, histogram, RADIX_BINS * tiles, scratch.scan_);
    batch.barrier();
    batch.dispatch(scatter_, {src_keys, src_values, histogram, dst_keys, dst_values}, push, groups);
    batch.barrier();
    std::swap(src_keys, dst_keys);
    std::swap(src_values, dst_values);
  }
  if (pass_count % 2 == 1) {  // the sorted pairs sit in the scratch buffers
    batch.copy(BufferRange(scratch.keys_, 0, bytes), keys);
    batch.copy(BufferRange(scratch.values_, 0, bytes), values);
    batch.barrier();
  }
}

}  // namespace e2egs::engine
