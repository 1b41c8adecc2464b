#pragma once
// Errors raised by the Vulkan runtime. A VulkanError carries the VkResult, the failing expression
// and where it was evaluated, so that a failure on a user's machine can be read without a debugger.

#include <vulkan/vulkan.h>

#include <source_location>
#include <stdexcept>
#include <string>
#include <string_view>

namespace e2egs::engine {

// Anything the engine cannot do on this device or with these arguments.
class EngineError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class VulkanError : public EngineError {
 public:
  VulkanError(VkResult result, std::string_view expression, std::source_location where);
  VkResult result() const noexcept { return result_; }

 private:
  VkResult result_;
};

std::string_view vk_result_name(VkResult result);

inline void check_vk(VkResult result, std::string_view expression,
                     std::source_location where = std::source_location::current()) {
  if (result != VK_SUCCESS) throw VulkanError(result, expression, where);
}

}  // namespace e2egs::engine

#define E2EGS_VK_CHECK(expr) ::e2egs::engine::check_vk((expr), #expr, std::source_location::current())
