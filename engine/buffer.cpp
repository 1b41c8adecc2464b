#include "engine/buffer.hpp"

#include "engine/commands.hpp"
#include "engine/error.hpp"

#include <fmt/format.h>

#include <utility>

namespace e2egs::engine {

Buffer::Buffer(const Context& context, VkDeviceSize bytes, MemoryUsage usage, std::string_view name)
    : device_(context.device()), size_(bytes), usage_(usage), name_(name) {
  if (bytes == 0) throw EngineError(fmt::format("buffer '{}' of zero bytes", name));
  if (usage == MemoryUsage::Device && bytes > context.info().max_storage_buffer_range)
    throw EngineError(fmt::format("buffer '{}' needs {} bytes, more than the device's storage-buffer "
                                  "range of {} bytes",
                                  name, bytes, context.info().max_storage_buffer_range));

  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = bytes;
  info.usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  if (usage == MemoryUsage::Device)
    info.usage |= VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer raw = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateBuffer(device_, &info, nullptr, &raw));
  buffer_ = UniqueBuffer(device_, raw);
  context.set_name(VK_OBJECT_TYPE_BUFFER, raw, name);

  VkMemoryRequirements requirements;
  vkGetBufferMemoryRequirements(device_, raw, &requirements);
  VkMemoryPropertyFlags required = 0, preferred = 0;
  switch (usage) {
    case MemoryUsage::Device:
      preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
      break;
    case MemoryUsage::Upload:
      required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
      preferred = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
      break;
    case MemoryUsage::Readback:
      required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
      preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
      break;
  }
  const uint32_t type = context.memory_type(requirements.memoryTypeBits, required, preferred);

  VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  alloc.allocationSize = requirements.size;
  alloc.memoryTypeIndex = type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkResult result = vkAllocateMemory(device_, &alloc, nullptr, &memory);
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw EngineError(fmt::format("out of memory allocating {} bytes for buffer '{}'", bytes, name));
  E2EGS_VK_CHECK(result);
  memory_ = UniqueMemory(device_, memory);
  context.set_name(VK_OBJECT_TYPE_DEVICE_MEMORY, memory, name);
  E2EGS_VK_CHECK(vkBindBufferMemory(device_, raw, memory, 0));

  if (usage != MemoryUsage::Device) {
    void* ptr = nullptr;
    E2EGS_VK_CHECK(vkMapMemory(device_, memory, 0, VK_WHOLE_SIZE, 0, &ptr));
    mapped_ = static_cast<std::byte*>(ptr);
    VkPhysicalDeviceMemoryProperties props;
    vkGetPhysicalDeviceMemoryProperties(context.physical_device(), &props);
    coherent_ = props.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  }
}

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
  if (this == &other) return *this;
  buffer_ = std::move(other.buffer_);
  memory_ = std::move(other.memory_);
  device_ = other.device_;
  size_ = std::exchange(other.size_, 0);
  usage_ = other.usage_;
  mapped_ = std::exchange(other.mapped_, nullptr);
  coherent_ = other.coherent_;
  name_ = std::move(other.name_);
  return *this;
}

Buffer::~Buffer() {
  // Unmapping is implicit in vkFreeMemory; the members release buffer before memory.
  buffer_.reset();
  memory_.reset();
}

std::byte* Buffer::mapped() const {
  if (!mapped_) throw EngineError(fmt::format("buffer '{}' is not host-visible", name_));
  return mapped_;
}

void Buffer::invalidate_mapped() const {
  if (coherent_ || !mapped_) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
  range.memory = memory_.get();
  range.size = VK_WHOLE_SIZE;
  E2EGS_VK_CHECK(vkInvalidateMappedMemoryRanges(device_, 1, &range));
}

void Buffer::flush_mapped() const {
  if (coherent_ || !mapped_) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
  range.memory = memory_.get();
  range.size = VK_WHOLE_SIZE;
  E2EGS_VK_CHECK(vkFlushMappedMemoryRanges(device_, 1, &range));
}

namespace {
void check_range(const Buffer& buffer, VkDeviceSize offset, size_t bytes, const char* what) {
  if (offset + bytes > buffer.size())
    throw EngineError(fmt::format("{} of {} bytes at offset {} overruns buffer '{}' of {} bytes", what,
                                  bytes, offset, buffer.name(), buffer.size()));
}
}  // namespace

void upload_bytes(const Context& context, const Buffer& dst, std::span<const std::byte> data,
                  VkDeviceSize dst_offset) {
  if (data.empty()) return;
  check_range(dst, dst_offset, data.size(), "upload");
  Buffer staging(context, data.size(), MemoryUsage::Upload, "staging upload");
  std::memcpy(staging.mapped(), data.data(), data.size());
  staging.flush_mapped();
  CommandBatch batch(context);
  batch.copy(BufferRange(staging), BufferRange(dst, dst_offset, data.size()));
  batch.submit_and_wait();
}

void download_bytes(const Context& context, const Buffer& src, std::span<std::byte> data,
                    VkDeviceSize src_offset) {
  if (data.empty()) return;
  check_range(src, src_offset, data.size(), "download");
  Buffer staging(context, data.size(), MemoryUsage::Readback, "staging readback");
  CommandBatch batch(context);
  batch.copy(BufferRange(src, src_offset, data.size()), BufferRange(staging));
  batch.submit_and_wait();
  staging.invalidate_mapped();
  std::memcpy(data.data(), staging.mapped(), data.size());
}

}  // namespace e2egs::engine
