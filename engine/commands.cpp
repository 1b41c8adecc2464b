#include "engine/commands.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace e2egs::engine {
namespace {
constexpr uint32_t kSetsPerPool = 256;
constexpr uint32_t kBuffersPerSet = 8;
constexpr uint32_t kMaxPasses = 512;
}  // namespace

Groups linear_groups(const DeviceInfo& device, uint64_t items, uint32_t per_group) {
  const uint64_t needed = std::max<uint64_t>(1, (items + per_group - 1) / per_group);
  const uint64_t max_x = std::min<uint64_t>(device.max_workgroup_count[0], 65535);
  if (needed <= max_x) return {static_cast<uint32_t>(needed), 1, 1};
  const uint64_t y = (needed + max_x - 1) / max_x;
  if (y > device.max_workgroup_count[1])
    throw EngineError(fmt::format("{} items need more workgroups than the device allows", items));
  return {static_cast<uint32_t>(max_x), static_cast<uint32_t>(y), 1};
}

CommandBatch::CommandBatch(const Context& context, Profiler* profiler)
    : context_(context), profiler_(context.info().timestamps ? profiler : nullptr) {
  VkDevice device = context_.device();
  VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  alloc.commandPool = context_.command_pool();
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  E2EGS_VK_CHECK(vkAllocateCommandBuffers(device, &alloc, &cmd_));

  VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence fence = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateFence(device, &fence_info, nullptr, &fence));
  fence_ = UniqueFence(device, fence);

  if (profiler_) {
    VkQueryPoolCreateInfo query_info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    query_info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    query_info.queryCount = 2 * kMaxPasses;
    VkQueryPool pool = VK_NULL_HANDLE;
    E2EGS_VK_CHECK(vkCreateQueryPool(device, &query_info, nullptr, &pool));
    queries_ = UniqueQueryPool(device, pool);
    query_capacity_ = 2 * kMaxPasses;
  }
  begin_recording();
}

CommandBatch::~CommandBatch() {
  // A batch destroyed while recording (an exception unwound past it) was never submitted.
  vkEndCommandBuffer(cmd_);
  vkFreeCommandBuffers(context_.device(), context_.command_pool(), 1, &cmd_);
}

void CommandBatch::begin_recording() {
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  E2EGS_VK_CHECK(vkBeginCommandBuffer(cmd_, &begin));
  if (queries_) vkCmdResetQueryPool(cmd_, queries_.get(), 0, query_capacity_);
  pass_names_.clear();
  open_pass_ = -1;
  pass_depth_ = 0;
  dispatches_ = 0;
}

VkDescriptorSet CommandBatch::allocate_set(VkDescriptorSetLayout layout) {
  VkDevice device = context_.device();
  while (true) {
    if (pool_in_use_ == pools_.size()) {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * kBuffersPerSet};
      VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      info.maxSets = kSetsPerPool;
      info.poolSizeCount = 1;
      info.pPoolSizes = &size;
      VkDescriptorPool pool = VK_NULL_HANDLE;
      E2EGS_VK_CHECK(vkCreateDescriptorPool(device, &info, nullptr, &pool));
      pools_.emplace_back(device, pool);
    }
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = pools_[pool_in_use_].get();
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkResult result = vkAllocateDescriptorSets(device, &alloc, &set);
    if (result == VK_SUCCESS) return set;
    if (result != VK_ERROR_OUT_OF_POOL_MEMORY && result != VK_ERROR_FRAGMENTED_POOL) E2EGS_VK_CHECK(result);
    ++pool_in_use_;
  }
}

void CommandBatch::dispatch(const ComputePipeline& pipeline, std::span<const BufferRange> buffers,
                            std::span<const std::byte> push, Groups groups) {
  if (buffers.size() != pipeline.storage_buffers)
    throw EngineError(fmt::format("kernel '{}' takes {} buffers, got {}", pipeline.name,
                                  pipeline.storage_buffers, buffers.size()));
  if (push.size() != pipeline.push_constant_bytes)
    throw EngineError(fmt::format("kernel '{}' takes {} bytes of push constants, got {}", pipeline.name,
                                  pipeline.push_constant_bytes, push.size()));
  if (buffers.size() > kBuffersPerSet)
    throw EngineError(fmt::format("kernel '{}' binds more than {} buffers", pipeline.name, kBuffersPerSet));
  const auto& limits = context_.info().max_workgroup_count;
  if (groups.x == 0 || groups.y == 0 || groups.z == 0) return;  // nothing to do
  if (groups.x > limits[0] || groups.y > limits[1] || groups.z > limits[2])
    throw EngineError(fmt::format("kernel '{}' dispatch {}x{}x{} exceeds the device's workgroup limits",
                                  pipeline.name, groups.x, groups.y, groups.z));

  VkDescriptorSet set = allocate_set(pipeline.set_layout.get());
  VkDescriptorBufferInfo infos[kBuffersPerSet];
  VkWriteDescriptorSet writes[kBuffersPerSet];
  for (size_t i = 0; i < buffers.size(); ++i) {
    if (buffers[i].buffer == VK_NULL_HANDLE)
      throw EngineError(fmt::format("kernel '{}' binding {} has no buffer", pipeline.name, i));
    infos[i] = {buffers[i].buffer, buffers[i].offset, buffers[i].size};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = static_cast<uint32_t>(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(context_.device(), static_cast<uint32_t>(buffers.size()), writes, 0, nullptr);

  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline.get());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout.get(), 0, 1, &set, 0, nullptr);
  if (!push.empty())
    vkCmdPushConstants(cmd_, pipeline.layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                       static_cast<uint32_t>(push.size()), push.data());
  vkCmdDispatch(cmd_, groups.x, groups.y, groups.z);
  ++dispatches_;
}

void CommandBatch::barrier() {
  VkMemoryBarrier memory{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  memory.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  memory.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                         VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
  const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  vkCmdPipelineBarrier(cmd_, stages, stages | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT, 0, 1, &memory, 0, nullptr,
                       0, nullptr);
}

void CommandBatch::fill(const BufferRange& range, uint32_t value) {
  if (range.size != VK_WHOLE_SIZE && range.size % 4 != 0)
    throw EngineError("fill size must be a multiple of 4 bytes");
  vkCmdFillBuffer(cmd_, range.buffer, range.offset, range.size, value);
}

void CommandBatch::copy(const BufferRange& src, const BufferRange& dst) {
  const VkDeviceSize bytes = std::min(src.size, dst.size);
  if (bytes == 0 || bytes == VK_WHOLE_SIZE) throw EngineError("copy needs an explicit, non-zero size");
  VkBufferCopy region{src.offset, dst.offset, bytes};
  vkCmdCopyBuffer(cmd_, src.buffer, dst.buffer, 1, &region);
}

void CommandBatch::update(const BufferRange& dst, std::span<const std::byte> data) {
  if (data.size() % 4 != 0) throw EngineError("update size must be a multiple of 4 bytes");
  constexpr size_t kMaxUpdate = 65536;  // the limit of vkCmdUpdateBuffer
  for (size_t done = 0; done < data.size(); done += kMaxUpdate) {
    const size_t bytes = std::min(kMaxUpdate, data.size() - done);
    vkCmdUpdateBuffer(cmd_, dst.buffer, dst.offset + done, bytes, data.data() + done);
  }
}

void CommandBatch::begin_pass(const std::string& name) {
  if (!profiler_) return;
  if (pass_depth_++ > 0) return;
  if (pass_names_.size() >= kMaxPasses) return;  // further passes go untimed
  open_pass_ = static_cast<int>(pass_names_.size());
  pass_names_.push_back(name);
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_.get(), 2 * open_pass_);
}

void CommandBatch::end_pass() {
  if (!profiler_ || pass_depth_ == 0) return;
  if (--pass_depth_ > 0 || open_pass_ < 0) return;
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_.get(), 2 * open_pass_ + 1);
  open_pass_ = -1;
}

void CommandBatch::submit_and_wait() {
  if (pass_depth_ > 0) pass_depth_ = 1, end_pass();  // a pass still open ends here
  // Host reads of readback buffers follow the fence; make the device's writes available to them.
  VkMemoryBarrier to_host{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  to_host.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  to_host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &to_host, 0, nullptr, 0, nullptr);
  E2EGS_VK_CHECK(vkEndCommandBuffer(cmd_));

  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd_;
  VkFence fence = fence_.get();
  E2EGS_VK_CHECK(vkQueueSubmit(context_.queue(), 1, &submit, fence));
  E2EGS_VK_CHECK(vkWaitForFences(context_.device(), 1, &fence, VK_TRUE, std::numeric_limits<uint64_t>::max()));
  E2EGS_VK_CHECK(vkResetFences(context_.device(), 1, &fence));

  if (profiler_ && !pass_names_.empty()) {
    std::vector<uint64_t> stamps(2 * pass_names_.size());
    E2EGS_VK_CHECK(vkGetQueryPoolResults(context_.device(), queries_.get(), 0,
                                         static_cast<uint32_t>(stamps.size()), stamps.size() * sizeof(uint64_t),
                                         stamps.data(), sizeof(uint64_t),
                                         VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const double ns = context_.info().timestamp_period_ns;
    for (size_t i = 0; i < pass_names_.size(); ++i)
      profiler_->add(pass_names_[i], static_cast<double>(stamps[2 * i + 1] - stamps[2 * i]) * ns * 1e-6);
  }

  for (auto& pool : pools_) E2EGS_VK_CHECK(vkResetDescriptorPool(context_.device(), pool.get(), 0));
  pool_in_use_ = 0;
  E2EGS_VK_CHECK(vkResetCommandBuffer(cmd_, 0));
  begin_recording();
}

}  // namespace e2egs::engine
