#pragma once
// The Vulkan instance and logical device the engine computes on: device discovery and choice,
// the features the kernels rely on, debug names and the validation-message log.
//
// A Context is used from one thread at a time.

#include "engine/handle.hpp"

#include <vulkan/vulkan.h>

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace e2egs::engine {

// The largest workgroup of any kernel under shaders/ (1-D, 256 invocations: the sorts, scans and
// splatting); Vulkan promises only 128.
inline constexpr uint32_t kMaxWorkgroupInvocations = 256;

struct DeviceInfo {
  uint32_t index = 0;
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  std::string driver_name;
  // The subgroup size every compute pipeline runs with: the device's reported subgroupSize, which
  // the pipelines require of the driver where subgroup_size_control allows (engine/pipeline.cpp).
  // Without it some drivers (Intel's) run fewer active lanes than gl_SubgroupSize says, which the
  // kernels' scans and sums cannot survive; engine/subgroup_probe.hpp checks what a device runs.
  uint32_t subgroup_size = 0;
  uint32_t min_subgroup_size = 0;  // the range a pipeline may require (both subgroup_size without control)
  uint32_t max_subgroup_size = 0;
  uint32_t max_compute_workgroup_subgroups = 0;  // 0: not reported (no subgroup size control)
  bool subgroup_size_control = false;  // VK_EXT_subgroup_size_control, usable for compute pipelines
  bool subgroup_basic = false;
  bool subgroup_vote = false;
  bool subgroup_arithmetic = false;
  bool subgroup_ballot = false;
  bool subgroup_shuffle = false;
  bool float32_atomic_add_buffer = false;
  bool float32_atomic_add_shared = false;
  bool shader_int64 = false;
  uint32_t max_shared_memory_bytes = 0;
  uint64_t max_storage_buffer_range = 0;
  uint32_t max_push_constant_bytes = 0;
  std::array<uint32_t, 3> max_workgroup_count{};
  uint32_t max_workgroup_invocations = 0;
  std::array<uint32_t, 3> max_workgroup_size{};
  bool has_compute_queue = false;
  uint32_t compute_queue_family = 0;
  bool timestamps = false;
  double timestamp_period_ns = 0.0;

  std::string type_name() const;
  std::string api_version_string() const;
  // Requirements of the engine's kernels this device does not meet, in words; empty when usable.
  std::vector<std::string> missing_requirements() const;
};

// Collects what the validation layer (and the loader) report. Tests fail on any entry.
class ValidationLog {
 public:
  void add(std::string message);
  std::vector<std::string> take();
  size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

struct ContextOptions {
  // Index ("0") or case-insensitive name substring ("llvmpipe"); empty: the best usable device.
  std::string device;
  bool validation = false;
  // Pretend the device lacks float32 atomic add, so that fallback paths can be tested anywhere.
  bool disable_float_atomics = false;
};

class Instance {
 public:
  explicit Instance(bool validation, ValidationLog* log);
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  VkInstance get() const noexcept { return instance_; }
  bool debug_utils() const noexcept { return debug_utils_; }
  std::vector<DeviceInfo> devices() const;
  VkPhysicalDevice physical_device(uint32_t index) const;

 private:
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  bool debug_utils_ = false;
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Every Vulkan device on this machine, usable or not, with what it lacks.
  static std::vector<DeviceInfo> list_devices();
  // The device `selector` names (see ContextOptions::device) among `devices`; throws EngineError
  // with the reason when none fits.
  static const DeviceInfo& choose_device(const std::vector<DeviceInfo>& devices,
                                         std::string_view selector);

  VkDevice device() const noexcept { return device_; }
  VkPhysicalDevice physical_device() const noexcept { return physical_device_; }
  VkQueue queue() const noexcept { return queue_; }
  VkCommandPool command_pool() const noexcept { return command_pool_.get(); }
  const DeviceInfo& info() const noexcept { return info_; }
  bool float_atomics() const noexcept { return float_atomics_; }
  // Whether pipelines require info().subgroup_size of the driver (see DeviceInfo::subgroup_size).
  bool requires_subgroup_size() const noexcept { return info_.subgroup_size_control; }
  ValidationLog& validation_log() noexcept { return *validation_log_; }
  bool validation_enabled() const noexcept { return validation_; }

  void set_name(VkObjectType type, uint64_t handle, std::string_view name) const;
  template <typename Handle>
  void set_name(VkObjectType type, Handle handle, std::string_view name) const {
    set_name(type, reinterpret_cast<uint64_t>(handle), name);
  }

  // A memory type allowed by `type_bits` with all `required` flags, preferring `preferred` ones.
  uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                       VkMemoryPropertyFlags preferred) const;

 private:
  std::unique_ptr<ValidationLog> validation_log_;
  std::unique_ptr<Instance> instance_;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  DeviceInfo info_;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  UniqueCommandPool command_pool_;
  VkPhysicalDeviceMemoryProperties memory_properties_{};
  PFN_vkSetDebugUtilsObjectNameEXT set_object_name_ = nullptr;
  bool float_atomics_ = false;
  bool validation_ = false;
};

}  // namespace e2egs::engine
