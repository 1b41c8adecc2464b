#pragma once
// Buffers: device-local storage for kernels, host-visible staging for uploads and readbacks.
// One VkDeviceMemory per buffer: the engine holds few, large buffers.

#include "engine/context.hpp"

#include <cstddef>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace e2egs::engine {

enum class MemoryUsage {
  Device,    // kernel storage; filled and read through transfer commands
  Upload,    // host-visible, written by the CPU, source of copies
  Readback,  // host-visible and cached where possible, destination of copies
};

class Buffer {
 public:
  Buffer() = default;
  Buffer(const Context& context, VkDeviceSize bytes, MemoryUsage usage, std::string_view name);
  Buffer(Buffer&&) noexcept;
  Buffer& operator=(Buffer&&) noexcept;
  ~Buffer();

  VkBuffer handle() const noexcept { return buffer_.get(); }
  VkDeviceSize size() const noexcept { return size_; }
  const std::string& name() const noexcept { return name_; }
  MemoryUsage usage() const noexcept { return usage_; }
  explicit operator bool() const noexcept { return static_cast<bool>(buffer_); }

  // Host-visible buffers only.
  std::byte* mapped() const;
  void invalidate_mapped() const;  // before reading what the device wrote (non-coherent memory)
  void flush_mapped() const;       // after writing on the host (non-coherent memory)

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  UniqueBuffer buffer_;
  UniqueMemory memory_;
  VkDeviceSize size_ = 0;
  MemoryUsage usage_ = MemoryUsage::Device;
  std::byte* mapped_ = nullptr;
  bool coherent_ = true;
  std::string name_;
};

// A byte range of a buffer as a kernel binding or a copy endpoint sees it.
struct BufferRange {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = VK_WHOLE_SIZE;

  BufferRange() = default;
  BufferRange(const Buffer& b) : buffer(b.handle()), offset(0), size(b.size()) {}  // NOLINT
  BufferRange(const Buffer& b, VkDeviceSize off, VkDeviceSize bytes)
      : buffer(b.handle()), offset(off), size(bytes) {}
};

// Synchronous transfers for setup and tests; hot paths record copies into a CommandBatch.
void upload_bytes(const Context& context, const Buffer& dst, std::span<const std::byte> data,
                  VkDeviceSize dst_offset = 0);
void download_bytes(const Context& context, const Buffer& src, std::span<std::byte> data,
                    VkDeviceSize src_offset = 0);

template <typename T>
void upload(const Context& context, const Buffer& dst, std::span<const T> data, VkDeviceSize dst_offset = 0) {
  upload_bytes(context, dst, std::as_bytes(data), dst_offset);
}
template <typename T>
void upload(const Context& context, const Buffer& dst, const std::vector<T>& data, VkDeviceSize dst_offset = 0) {
  upload(context, dst, std::span<const T>(data), dst_offset);
}
template <typename T>
std::vector<T> download(const Context& context, const Buffer& src, size_t count, VkDeviceSize src_offset = 0) {
  std::vector<T> out(count);
  download_bytes(context, src, std::as_writable_bytes(std::span<T>(out)), src_offset);
  return out;
}

// A device buffer sized for `count` elements of T (at least one, since Vulkan has no empty buffers).
template <typename T>
Buffer device_buffer(const Context& context, size_t count, std::string_view name) {
  const size_t n = count == 0 ? 1 : count;
  return Buffer(context, static_cast<VkDeviceSize>(n * sizeof(T)), MemoryUsage::Device, name);
}

}  // namespace e2egs::engine
