#pragma once
// Exclusive prefix sum of uint32 on the GPU: out[i] = in[0] + ... + in[i-1] (mod 2^32).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"

#include <vector>

namespace e2egs::engine {

class Scan {
 public:
  // Block totals of every level of the recursive scan, for counts up to capacity().
  class Scratch {
   public:
    Scratch() = default;
    Scratch(const Context& context, uint32_t max_count);
    uint32_t capacity() const noexcept { return capacity_; }

   private:
    friend class Scan;
    std::vector<Buffer> levels_;
    uint32_t capacity_ = 0;
  };

  explicit Scan(PipelineCache& cache);

  // `in` may be the same range as `out`. Records dispatches and the barriers between them; the
  // caller adds a barrier before reading `out`.
  void record(CommandBatch& batch, const BufferRange& in, const BufferRange& out, uint32_t count,
              Scratch& scratch) const;

 private:
  void record_level(CommandBatch& batch, const BufferRange& in, const BufferRange& out, uint32_t count,
                    Scratch& scratch, size_t level) const;
  const ComputePipeline& blocks_;
  const ComputePipeline& add_;
};

}  // namespace e2egs::engine
