#pragma once
// Records many dispatches, copies and barriers into one command buffer and submits them at once:
// one submit and fence wait costs ~150 µs on lavapipe, so kernels are batched, never submitted
// one by one.

#include "engine/buffer.hpp"
#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"

#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace e2egs::engine {

struct Groups {
  uint32_t x = 1, y = 1, z = 1;
};

// Enough workgroups of `per_group` items for `items` items, folded into y when x would exceed the
// device limit. Kernels rebuild the linear index as WorkGroupID.x + WorkGroupID.y * NumWorkGroups.x
// and skip the padding.
Groups linear_groups(const DeviceInfo& device, uint64_t items, uint32_t per_group);

class CommandBatch {
 public:
  explicit CommandBatch(const Context& context, Profiler* profiler = nullptr);
  ~CommandBatch();
  CommandBatch(const CommandBatch&) = delete;
  CommandBatch& operator=(const CommandBatch&) = delete;

  void dispatch(const ComputePipeline& pipeline, std::span<const BufferRange> buffers,
                std::span<const std::byte> push, Groups groups);

  template <typename Push>
  void dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferRange> buffers,
                const Push& push, Groups groups) {
    static_assert(std::is_trivially_copyable_v<Push>);
    dispatch(pipeline, std::span<const BufferRange>(buffers.begin(), buffers.size()),
             std::as_bytes(std::span<const Push>(&push, 1)), groups);
  }

  // Makes every earlier compute or transfer write visible to every later compute, transfer or
  // indirect read. The engine's kernels are bandwidth-bound chains, so one global barrier between
  // dependent steps costs nothing a finer barrier would save.
  void barrier();
  void fill(const BufferRange& range, uint32_t value);
  void copy(const BufferRange& src, const BufferRange& dst);
  // Small host data written in the command stream (no staging buffer); a multiple of 4 bytes.
  void update(const BufferRange& dst, std::span<const std::byte> data);

  // GPU time of everything recorded between begin_pass and end_pass goes to the profiler. A pass
  // begun inside another is timed as part of the outer one, so that a caller can time a kernel
  // wrapper that names its own pass.
  void begin_pass(const std::string& name);
  void end_pass();

  // Submits what was recorded, waits, collects pass times, and starts recording anew.
  void submit_and_wait();
  uint32_t dispatch_count() const noexcept { return dispatches_; }
  const Context& context() const noexcept { return context_; }

 private:
  void begin_recording();
  VkDescriptorSet allocate_set(VkDescriptorSetLayout layout);

  const Context& context_;
  Profiler* profiler_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  UniqueFence fence_;
  std::vector<UniqueDescriptorPool> pools_;
  size_t pool_in_use_ = 0;
  UniqueQueryPool queries_;
  uint32_t query_capacity_ = 0;
  std::vector<std::string> pass_names_;  // pass i uses queries 2i and 2i+1
  int open_pass_ = -1;     // the timed pass, -1 when none
  uint32_t pass_depth_ = 0;  // begin_pass calls not yet ended
  uint32_t dispatches_ = 0;
};

// Scope guard for CommandBatch::begin_pass / end_pass.
class PassScope {
 public:
  PassScope(CommandBatch& batch, const std::string& name) : batch_(batch) { batch_.begin_pass(name); }
  ~PassScope() { batch_.end_pass(); }
  PassScope(const PassScope&) = delete;
  PassScope& operator=(const PassScope&) = delete;

 private:
  CommandBatch& batch_;
};

}  // namespace e2egs::engine
