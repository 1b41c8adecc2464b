#pragma once
// Stable key-value radix sort of uint32 pairs on the GPU, by the low `key_bits` bits of the key
// (1..32); higher key bits are ignored and carried along. 4 bits per pass. Up to
// small_sort_limit() pairs the whole sort is one dispatch of one workgroup (radix_sort_small),
// above it three dispatches a pass over tiles of the array; both give the same permutation.
// The limit: 16384 on CPU devices (lavapipe: 2.4-2.7x faster at 2500 pairs, 1.5x at 16384, README
// "GPU primitives"); one tile (2048) elsewhere, where one workgroup walks the pairs as a tile of the
// tiled sort does (not measured on a GPU).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "engine/primitives/scan.hpp"

namespace e2egs::engine {

class RadixSort {
 public:
  class Scratch {
   public:
    Scratch() = default;
    Scratch(const Context& context, uint32_t max_count);
    uint32_t capacity() const noexcept { return capacity_; }

   private:
    friend class RadixSort;
    Buffer keys_, values_, histogram_;
    Scan::Scratch scan_;
    uint32_t capacity_ = 0;
  };

  explicit RadixSort(PipelineCache& cache);

  // Sorts in place: the result is in `keys` / `values`. The caller adds a barrier before reading.
  void record(CommandBatch& batch, const BufferRange& keys, const BufferRange& values, uint32_t count,
              uint32_t key_bits, Scratch& scratch) const;
  // Always the tiled dispatches (for tests and benchmarks of the two paths).
  void record_tiled(CommandBatch& batch, const BufferRange& keys, const BufferRange& values, uint32_t count,
                    uint32_t key_bits, Scratch& scratch) const;

  static uint32_t passes(uint32_t key_bits);
  uint32_t small_sort_limit() const noexcept { return small_limit_; }

 private:
  Scan scan_;
  const ComputePipeline& histogram_;
  const ComputePipeline& scatter_;
  const ComputePipeline& small_;
  uint32_t small_limit_;
};

}  // namespace e2egs::engine
