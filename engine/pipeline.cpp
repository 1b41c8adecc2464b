#include "engine/pipeline.hpp"

#include "engine/error.hpp"
#include "engine/primitives/subgroup_probe.hpp"
#include "engine/spirv_registry.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace e2egs::engine {

PipelineCache::PipelineCache(const Context& context) : context_(context) { check_subgroup_layout(*this); }

const ComputePipeline& PipelineCache::get(const KernelSignature& signature,
                                          std::span<const SpecConstant> constants) {
  Key key{std::string(signature.shader), {constants.begin(), constants.end()}};
  std::sort(key.constants.begin(), key.constants.end());
  auto it = pipelines_.find(key);
  if (it != pipelines_.end()) {
    const ComputePipeline& p = *it->second;
    if (p.storage_buffers != signature.storage_buffers ||
        p.push_constant_bytes != signature.push_constant_bytes)
      throw EngineError(fmt::format("kernel '{}' requested with two different signatures", signature.shader));
    return p;
  }
  auto pipeline = build(signature, key.constants);
  const ComputePipeline& ref = *pipeline;
  pipelines_.emplace(std::move(key), std::move(pipeline));
  return ref;
}

std::unique_ptr<ComputePipeline> PipelineCache::build(const KernelSignature& signature,
                                                      std::span<const SpecConstant> constants) const {
  auto words = find_spirv(signature.shader);
  if (!words) throw EngineError(fmt::format("no embedded SPIR-V module named '{}'", signature.shader));
  if (signature.push_constant_bytes > context_.info().max_push_constant_bytes)
    throw EngineError(fmt::format("kernel '{}' needs {} bytes of push constants; the device has {}",
                                  signature.shader, signature.push_constant_bytes,
                                  context_.info().max_push_constant_bytes));
  const VkDevice device = context_.device();
  auto out = std::make_unique<ComputePipeline>();
  out->name = std::string(signature.shader);
  out->storage_buffers = signature.storage_buffers;
  out->push_constant_bytes = signature.push_constant_bytes;

  std::vector<VkDescriptorSetLayoutBinding> bindings(signature.storage_buffers);
  for (uint32_t i = 0; i < signature.storage_buffers; ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  set_info.bindingCount = signature.storage_buffers;
  set_info.pBindings = bindings.data();
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &set_layout));
  out->set_layout = UniqueDescriptorSetLayout(device, set_layout);
  context_.set_name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, set_layout, out->name);

  VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, signature.push_constant_bytes};
  VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &set_layout;
  layout_info.pushConstantRangeCount = signature.push_constant_bytes > 0 ? 1 : 0;
  layout_info.pPushConstantRanges = &push;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreatePipelineLayout(device, &layout_info, nullptr, &layout));
  out->layout = UniquePipelineLayout(device, layout);
  context_.set_name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, layout, out->name);

  VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  module_info.codeSize = words->size() * sizeof(uint32_t);
  module_info.pCode = words->data();
  VkShaderModule raw_module = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateShaderModule(device, &module_info, nullptr, &raw_module));
  UniqueShaderModule module(device, raw_module);

  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> values;
  for (const SpecConstant& c : constants) {
    entries.push_back({c.id, static_cast<uint32_t>(values.size() * sizeof(uint32_t)), sizeof(uint32_t)});
    values.push_back(c.value);
  }
  VkSpecializationInfo specialization{};
  specialization.mapEntryCount = static_cast<uint32_t>(entries.size());
  specialization.pMapEntries = entries.data();
  specialization.dataSize = values.size() * sizeof(uint32_t);
  specialization.pData = values.data();

  VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = raw_module;
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = entries.empty() ? nullptr : &specialization;
  // Kernels index shared memory by gl_SubgroupID and scan across gl_SubgroupSize lanes: both must
  // describe the subgroups that actually run (DeviceInfo::subgroup_size).
  VkPipelineShaderStageRequiredSubgroupSizeCreateInfoEXT required_size{
      VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_REQUIRED_SUBGROUP_SIZE_CREATE_INFO_EXT};
  required_size.requiredSubgroupSize = context_.info().subgroup_size;
  if (context_.requires_subgroup_size()) info.stage.pNext = &required_size;
  info.layout = layout;
  VkPipeline pipeline = VK_NULL_HANDLE;
  E2EGS_VK_CHECK(vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
  out->pipeline = UniquePipeline(device, pipeline);
  context_.set_name(VK_OBJECT_TYPE_PIPELINE, pipeline, out->name);
  return out;
}

}  // namespace e2egs::engine
