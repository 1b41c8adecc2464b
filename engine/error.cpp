#include "engine/error.hpp"

#include <fmt/format.h>

namespace e2egs::engine {

std::string_view vk_result_name(VkResult result) {
  switch (result) {
#define E2EGS_CASE(name) \
  case name:             \
    return #name;
    E2EGS_CASE(VK_SUCCESS)
    E2EGS_CASE(VK_NOT_READY)
    E2EGS_CASE(VK_TIMEOUT)
    E2EGS_CASE(VK_INCOMPLETE)
    E2EGS_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    E2EGS_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    E2EGS_CASE(VK_ERROR_INITIALIZATION_FAILED)
    E2EGS_CASE(VK_ERROR_DEVICE_LOST)
    E2EGS_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    E2EGS_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    E2EGS_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    E2EGS_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    E2EGS_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    E2EGS_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    E2EGS_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    E2EGS_CASE(VK_ERROR_FRAGMENTED_POOL)
    E2EGS_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
    E2EGS_CASE(VK_ERROR_INVALID_SHADER_NV)
    E2EGS_CASE(VK_ERROR_UNKNOWN)
#undef E2EGS_CASE
    default:
      return "VK_RESULT_UNKNOWN";
  }
}

VulkanError::VulkanError(VkResult result, std::string_view expression, std::source_location where)
    : EngineError(fmt::format("Vulkan call failed with {} ({}): {} at {}:{}", vk_result_name(result),
                              static_cast<int>(result), expression, where.file_name(), where.line())),
      result_(result) {}

}  // namespace e2egs::engine
