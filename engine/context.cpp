#include "engine/context.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <cstring>

namespace e2egs::engine {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                void* user) {
  const char* level = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? "error" : "warning";
  std::string message = fmt::format("vulkan {}: {}", level, data->pMessage ? data->pMessage : "");
  std::fprintf(stderr, "%s\n", message.c_str());
  if (user) static_cast<ValidationLog*>(user)->add(std::move(message));
  return VK_FALSE;
}

bool has_layer(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool has_instance_extension(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateInstanceExtensionProperties(nullptr, &count, extensions.data());
  return std::any_of(extensions.begin(), extensions.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

bool has_device_extension(VkPhysicalDevice device, const char* name) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data());
  return std::any_of(extensions.begin(), extensions.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

VkDebugUtilsMessengerCreateInfoEXT messenger_info(ValidationLog* log) {
  VkDebugUtilsMessengerCreateInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  info.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType =
      VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT;
  info.pfnUserCallback = on_debug_message;
  info.pUserData = log;
  return info;
}

// An extension's feature struct as the device fills it (its pNext left null).
template <typename Features>
Features extension_features(VkPhysicalDevice device, VkStructureType type) {
  Features features{};
  features.sType = type;
  VkPhysicalDeviceFeatures2 chain{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  chain.pNext = &features;
  vkGetPhysicalDeviceFeatures2(device, &chain);
  features.pNext = nullptr;
  return features;
}

// Puts an extension's feature struct at the head of the chain that device creation reads.
template <typename Features>
void chain_features(VkPhysicalDeviceFeatures2& chain, Features& features) {
  features.pNext = chain.pNext;
  chain.pNext = &features;
}

DeviceInfo describe(VkPhysicalDevice device, uint32_t index) {
  DeviceInfo info;
  info.index = index;

  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  subgroup.pNext = &driver;
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  props.pNext = &subgroup;
  vkGetPhysicalDeviceProperties2(device, &props);
  const VkPhysicalDeviceLimits& limits = props.properties.limits;

  info.name = props.properties.deviceName;
  info.type = props.properties.deviceType;
  info.api_version = props.properties.apiVersion;
  info.driver_name = driver.driverName;
  info.subgroup_size = subgroup.subgroupSize;
  info.min_subgroup_size = info.max_subgroup_size = subgroup.subgroupSize;
  const bool compute_stage = subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT;
  info.subgroup_basic = compute_stage && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_BASIC_BIT);
  info.subgroup_vote = compute_stage && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_VOTE_BIT);
  info.subgroup_arithmetic =
      compute_stage && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
  info.subgroup_ballot = compute_stage && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_BALLOT_BIT);
  info.subgroup_shuffle =
      compute_stage && (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT);
  info.max_shared_memory_bytes = limits.maxComputeSharedMemorySize;
  info.max_storage_buffer_range = limits.maxStorageBufferRange;
  info.max_push_constant_bytes = limits.maxPushConstantsSize;
  for (int i = 0; i < 3; ++i) info.max_workgroup_count[i] = limits.maxComputeWorkGroupCount[i];
  info.max_workgroup_invocations = limits.maxComputeWorkGroupInvocations;
  for (int i = 0; i < 3; ++i) info.max_workgroup_size[i] = limits.maxComputeWorkGroupSize[i];
  info.timestamp_period_ns = limits.timestampPeriod;

  VkPhysicalDeviceFeatures features{};
  vkGetPhysicalDeviceFeatures(device, &features);
  info.shader_int64 = features.shaderInt64;

  if (has_device_extension(device, VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME)) {
    const auto control = extension_features<VkPhysicalDeviceSubgroupSizeControlFeaturesEXT>(
        device, VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES_EXT);
    VkPhysicalDeviceSubgroupSizeControlPropertiesEXT range{
        VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_PROPERTIES_EXT};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &range;
    vkGetPhysicalDeviceProperties2(device, &props2);
    const bool compute = range.requiredSubgroupSizeStages & VK_SHADER_STAGE_COMPUTE_BIT;
    const bool in_range = range.minSubgroupSize <= info.subgroup_size && info.subgroup_size <= range.maxSubgroupSize;
    // Every kernel of up to kMaxWorkgroupInvocations invocations must fit in the subgroups allowed.
    const bool fits = uint64_t{info.subgroup_size} * range.maxComputeWorkgroupSubgroups >= kMaxWorkgroupInvocations;
    if (control.subgroupSizeControl && compute && in_range && fits) {
      info.subgroup_size_control = true;
      info.min_subgroup_size = range.minSubgroupSize;
      info.max_subgroup_size = range.maxSubgroupSize;
      info.max_compute_workgroup_subgroups = range.maxComputeWorkgroupSubgroups;
    }
  }

  if (has_device_extension(device, VK_EXT_SHADER_ATOMIC_FLOAT_EXTENSION_NAME)) {
    const auto atomics = extension_features<VkPhysicalDeviceShaderAtomicFloatFeaturesEXT>(
        device, VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_ATOMIC_FLOAT_FEATURES_EXT);
    info.float32_atomic_add_buffer = atomics.shaderBufferFloat32AtomicAdd;
    info.float32_atomic_add_shared = atomics.shaderSharedFloat32AtomicAdd;
  }

  uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &family_count, families.data());
  // Prefer a compute-only family (async compute on discrete GPUs), else any with compute.
  int best = -1;
  for (uint32_t f = 0; f < family_count; ++f) {
    if (!(families[f].queueFlags & VK_QUEUE_COMPUTE_BIT)) continue;
    const bool compute_only = !(families[f].queueFlags & VK_QUEUE_GRAPHICS_BIT);
    if (best < 0 || (compute_only && (families[best].queueFlags & VK_QUEUE_GRAPHICS_BIT)))
      best = static_cast<int>(f);
  }
  if (best >= 0) {
    info.has_compute_queue = true;
    info.compute_queue_family = static_cast<uint32_t>(best);
    info.timestamps = families[best].timestampValidBits > 0 && limits.timestampPeriod > 0;
  }
  return info;
}

int type_preference(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::string DeviceInfo::type_name() const {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

std::string DeviceInfo::api_version_string() const {
  return fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(api_version), VK_API_VERSION_MINOR(api_version),
                     VK_API_VERSION_PATCH(api_version));
}

std::vector<std::string> DeviceInfo::missing_requirements() const {
  std::vector<std::string> missing;
  if (api_version < VK_API_VERSION_1_2)
    missing.push_back(fmt::format("Vulkan 1.2 (device has {})", api_version_string()));
  if (!has_compute_queue) missing.emplace_back("a compute queue");
  if (!subgroup_basic) missing.emplace_back("subgroup basic operations in compute shaders");
  if (!subgroup_vote) missing.emplace_back("subgroup vote operations in compute shaders");
  if (!subgroup_arithmetic) missing.emplace_back("subgroup arithmetic in compute shaders");
  if (!subgroup_ballot) missing.emplace_back("subgroup ballot in compute shaders");
  if (subgroup_size < 4) missing.push_back(fmt::format("subgroup size >= 4 (device has {})", subgroup_size));
  if (max_shared_memory_bytes < 16384)
    missing.push_back(fmt::format("16 KiB of shared memory (device has {})", max_shared_memory_bytes));
  if (max_push_constant_bytes < 128) missing.emplace_back("128 bytes of push constants");
  if (max_workgroup_invocations < kMaxWorkgroupInvocations || max_workgroup_size[0] < kMaxWorkgroupInvocations)
    missing.push_back(fmt::format("workgroups of {} invocations (device has {}, {} in x)", kMaxWorkgroupInvocations,
                                  max_workgroup_invocations, max_workgroup_size[0]));
  return missing;
}

void ValidationLog::add(std::string message) {
  std::lock_guard lock(mutex_);
  messages_.push_back(std::move(message));
}

std::vector<std::string> ValidationLog::take() {
  std::lock_guard lock(mutex_);
  return std::exchange(messages_, {});
}

size_t ValidationLog::size() const {
  std::lock_guard lock(mutex_);
  return messages_.size();
}

// ---------------------------------------------------------------------------------------------

Instance::Instance(bool validation, ValidationLog* log) {
  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  if (validation) {
    if (!has_layer(kValidationLayer))
      throw EngineError(fmt::format("validation requested but the layer {} is not installed "
                                    "(Debian package vulkan-validationlayers)",
                                    kValidationLayer));
    layers.push_back(kValidationLayer);
  }
  debug_utils_ = has_instance_extension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  if (debug_utils_) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);

  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "e2egs";
  app.pEngineName = "e2egs";
  app.apiVersion = VK_API_VERSION_1_2;

  VkDebugUtilsMessengerCreateInfoEXT messenger = messenger_info(log);
  VkInstanceCreateInfo create{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  create.pApplicationInfo = &app;
  create.enabledLayerCount = static_cast<uint32_t>(layers.size());
  create.ppEnabledLayerNames = layers.data();
  create.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  create.ppEnabledExtensionNames = extensions.data();
  if (debug_utils_) create.pNext = &messenger;  // also catches messages of instance creation
  VkResult result = vkCreateInstance(&create, nullptr, &instance_);
  if (result == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw EngineError("no Vulkan 1.2 driver found (install mesa-vulkan-drivers for lavapipe)");
  E2EGS_VK_CHECK(result);

  if (debug_utils_) {
    auto create_messenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (create_messenger) E2EGS_VK_CHECK(create_messenger(instance_, &messenger, nullptr, &messenger_));
  }
}

Instance::~Instance() {
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
}

VkPhysicalDevice Instance::physical_device(uint32_t index) const {
  uint32_t count = 0;
  E2EGS_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  E2EGS_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  if (index >= count) throw EngineError(fmt::format("device index {} out of range", index));
  return devices[index];
}

std::vector<DeviceInfo> Instance::devices() const {
  uint32_t count = 0;
  E2EGS_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  E2EGS_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  std::vector<DeviceInfo> infos;
  for (uint32_t i = 0; i < count; ++i) infos.push_back(describe(devices[i], i));
  return infos;
}

// ---------------------------------------------------------------------------------------------

std::vector<DeviceInfo> Context::list_devices() {
  Instance instance(false, nullptr);
  return instance.devices();
}

const DeviceInfo& Context::choose_device(const std::vector<DeviceInfo>& devices,
                                         std::string_view selector) {
  if (devices.empty()) throw EngineError("no Vulkan device found (install mesa-vulkan-drivers for lavapipe)");
  auto usable_or_throw = [](const DeviceInfo& d) -> const DeviceInfo& {
    auto missing = d.missing_requirements();
    if (!missing.empty()) {
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      throw EngineError(fmt::format("device {} ({}) cannot run the engine: it lacks {}", d.index, d.name, list));
    }
    return d;
  };
  if (!selector.empty()) {
    uint32_t index = 0;
    auto [end, ec] = std::from_chars(selector.data(), selector.data() + selector.size(), index);
    if (ec == std::errc() && end == selector.data() + selector.size()) {
      if (index >= devices.size())
        throw EngineError(fmt::format("device index {} out of range: {} device(s) available "
                                      "(see 'e2egs devices')",
                                      index, devices.size()));
      return usable_or_throw(devices[index]);
    }
    const std::string needle = lowercase(selector);
    for (const DeviceInfo& d : devices)
      if (lowercase(d.name).find(needle) != std::string::npos) return usable_or_throw(d);
    throw EngineError(fmt::format("no device name contains '{}' (see 'e2egs devices')", selector));
  }
  const DeviceInfo* best = nullptr;
  for (const DeviceInfo& d : devices) {
    if (!d.missing_requirements().empty()) continue;
    if (!best || type_preference(d.type) > type_preference(best->type)) best = &d;
  }
  if (!best) return usable_or_throw(devices.front());  // throws, naming what is missing
  return *best;
}

Context::Context(const ContextOptions& options)
    : validation_log_(std::make_unique<ValidationLog>()), validation_(options.validation) {
  instance_ = std::make_unique<Instance>(options.validation, validation_log_.get());
  std::vector<DeviceInfo> devices = instance_->devices();
  info_ = choose_device(devices, options.device);
  physical_device_ = instance_->physical_device(info_.index);
  vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_properties_);

  float_atomics_ = info_.float32_atomic_add_buffer && !options.disable_float_atomics;

  std::vector<const char*> extensions;
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  features.features.shaderInt64 = info_.shader_int64;
  VkPhysicalDeviceShaderAtomicFloatFeaturesEXT atomics{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_ATOMIC_FLOAT_FEATURES_EXT};
  if (info_.float32_atomic_add_buffer) {
    extensions.push_back(VK_EXT_SHADER_ATOMIC_FLOAT_EXTENSION_NAME);
    atomics.shaderBufferFloat32AtomicAdd = VK_TRUE;
    atomics.shaderSharedFloat32AtomicAdd = info_.float32_atomic_add_shared;
    chain_features(features, atomics);
  }
  VkPhysicalDeviceSubgroupSizeControlFeaturesEXT subgroup_control{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES_EXT};
  if (info_.subgroup_size_control) {
    extensions.push_back(VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
    subgroup_control.subgroupSizeControl = VK_TRUE;
    chain_features(features, subgroup_control);
  }

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue.queueFamilyIndex = info_.compute_queue_family;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;

  VkDeviceCreateInfo create{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  create.pNext = &features;
  create.queueCreateInfoCount = 1;
  create.pQueueCreateInfos = &queue;
  create.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  create.ppEnabledExtensionNames = extensions.data();
  E2EGS_VK_CHECK(vkCreateDevice(physical_device_, &create, nullptr, &device_));
  vkGetDeviceQueue(device_, info_.compute_queue_family, 0, &queue_);

  if (instance_->debug_utils())
    set_object_name_ = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
        vkGetInstanceProcAddr(instance_->get(), "vkSetDebugUtilsObjectNameEXT"));

  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = info_.compute_queue_family;
  VkCommandPool raw_pool = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateCommandPool(device_, &pool, nullptr, &raw_pool));
  command_pool_ = UniqueCommandPool(device_, raw_pool);
  set_name(VK_OBJECT_TYPE_COMMAND_POOL, raw_pool, "e2egs command pool");
}

Context::~Context() {
  if (device_ != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device_);
    command_pool_.reset();
    vkDestroyDevice(device_, nullptr);
  }
}

void Context::set_name(VkObjectType type, uint64_t handle, std::string_view name) const {
  if (!set_object_name_) return;
  std::string owned(name);
  VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = owned.c_str();
  set_object_name_(device_, &info);
}

uint32_t Context::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                              VkMemoryPropertyFlags preferred) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory_properties_.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    const VkMemoryPropertyFlags flags = memory_properties_.memoryTypes[i].propertyFlags;
    if ((flags & required) != required) continue;
    if ((flags & preferred) == preferred) return i;
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  if (fallback < 0)
    throw EngineError(fmt::format("no memory type with properties 0x{:x} on {}", required, info_.name));
  return static_cast<uint32_t>(fallback);
}

}  // namespace e2egs::engine
