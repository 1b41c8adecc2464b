#pragma once
// Sum and max of float or uint32 buffers on the GPU, into one element of a result buffer.
// Float max returns NaN if any input is NaN; an empty input gives 0 (sums), -inf or 0 (max).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"

namespace e2egs::engine {

enum class ReduceOp : uint32_t { SumFloat = 0, MaxFloat = 1, SumUint = 2, MaxUint = 3 };

class Reduce {
 public:
  class Scratch {
   public:
    Scratch() = default;
    explicit Scratch(const Context& context);

   private:
    friend class Reduce;
    Buffer partials_;
  };

  explicit Reduce(PipelineCache& cache);

  // Writes the reduction of input[0..count) to result (4 bytes). The caller adds a barrier
  // before reading it.
  void record(CommandBatch& batch, ReduceOp op, const BufferRange& input, uint32_t count,
              const BufferRange& result, Scratch& scratch) const;

 private:
  PipelineCache& cache_;
};

}  // namespace e2egs::engine
