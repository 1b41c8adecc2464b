#include "engine/context.hpp"
#include "engine/error.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

namespace e2egs::engine {
namespace {

// A device that meets every requirement at its bound.
DeviceInfo minimal_usable_device() {
  DeviceInfo d;
  d.name = "bound device";
  d.api_version = VK_API_VERSION_1_2;
  d.has_compute_queue = true;
  d.subgroup_basic = d.subgroup_vote = d.subgroup_arithmetic = d.subgroup_ballot = true;
  d.subgroup_size = 4;
  d.max_shared_memory_bytes = 16384;
  d.max_push_constant_bytes = 128;
  d.max_workgroup_invocations = kMaxWorkgroupInvocations;
  d.max_workgroup_size = {kMaxWorkgroupInvocations, 128, 64};
  return d;
}

TEST(DeviceRequirements, EachMissingRequirementIsNamed) {
  EXPECT_EQ(minimal_usable_device().missing_requirements(), std::vector<std::string>{});
  const std::vector<std::pair<std::function<void(DeviceInfo&)>, std::string>> cases = {
      {[](DeviceInfo& d) { d.api_version = VK_MAKE_API_VERSION(0, 1, 1, 0); }, "Vulkan 1.2 (device has 1.1.0)"},
      {[](DeviceInfo& d) { d.has_compute_queue = false; }, "a compute queue"},
      {[](DeviceInfo& d) { d.subgroup_basic = false; }, "subgroup basic operations in compute shaders"},
      {[](DeviceInfo& d) { d.subgroup_vote = false; }, "subgroup vote operations in compute shaders"},
      {[](DeviceInfo& d) { d.subgroup_arithmetic = false; }, "subgroup arithmetic in compute shaders"},
      {[](DeviceInfo& d) { d.subgroup_ballot = false; }, "subgroup ballot in compute shaders"},
      {[](DeviceInfo& d) { d.subgroup_size = 2; }, "subgroup size >= 4 (device has 2)"},
      {[](DeviceInfo& d) { d.max_shared_memory_bytes = 16383; }, "16 KiB of shared memory (device has 16383)"},
      {[](DeviceInfo& d) { d.max_push_constant_bytes = 124; }, "128 bytes of push constants"},
      {[](DeviceInfo& d) { d.max_workgroup_invocations = 128; },
       "workgroups of 256 invocations (device has 128, 256 in x)"},
      {[](DeviceInfo& d) { d.max_workgroup_size[0] = 128; },
       "workgroups of 256 invocations (device has 256, 128 in x)"},
  };
  for (const auto& [edit, expected] : cases) {
    DeviceInfo d = minimal_usable_device();
    edit(d);
    EXPECT_EQ(d.missing_requirements(), std::vector<std::string>{expected});
  }
}

TEST(DeviceRequirements, TheChoiceSkipsAnUnusableDeviceAndNamesWhatTheOnlyOneLacks) {
  DeviceInfo lacking = minimal_usable_device();
  lacking.index = 0;
  lacking.name = "small device";
  lacking.max_workgroup_invocations = 128;
  DeviceInfo usable = minimal_usable_device();
  usable.index = 1;
  const std::vector<DeviceInfo> both = {lacking, usable};
  EXPECT_EQ(&Context::choose_device(both, ""), &both[1]);
  try {
    Context::choose_device({lacking}, "");
    ADD_FAILURE() << "an unusable device was chosen";
  } catch (const EngineError& e) {
    EXPECT_EQ(std::string(e.what()),
              "device 0 (small device) cannot run the engine: it lacks workgroups of 256 invocations (device has "
              "128, 256 in x)");
  }
}

}  // namespace
}  // namespace e2egs::engine
