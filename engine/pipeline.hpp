#pragma once
// Compute pipelines built once per (shader, specialisation constants) and kept for the life of
// the Context. Every binding of every kernel is a storage buffer at set 0, binding 0..N-1.

#include "engine/context.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace e2egs::engine {

struct SpecConstant {
  uint32_t id = 0;
  uint32_t value = 0;  // bit pattern: floats go through std::bit_cast
  auto operator<=>(const SpecConstant&) const = default;
};

// What a kernel declares about itself; its typed wrapper passes this to the cache.
struct KernelSignature {
  std::string_view shader;       // name in the SPIR-V registry
  uint32_t storage_buffers = 0;  // bindings 0..storage_buffers-1
  uint32_t push_constant_bytes = 0;
};

struct ComputePipeline {
  std::string name;
  uint32_t storage_buffers = 0;
  uint32_t push_constant_bytes = 0;
  UniqueDescriptorSetLayout set_layout;
  UniquePipelineLayout layout;
  UniquePipeline pipeline;
};

class PipelineCache {
 public:
  // Checks first that the device runs the subgroups the kernels assume (check_subgroup_layout).
  explicit PipelineCache(const Context& context);
  PipelineCache(const PipelineCache&) = delete;
  PipelineCache& operator=(const PipelineCache&) = delete;

  const ComputePipeline& get(const KernelSignature& signature,
                             std::span<const SpecConstant> constants = {});
  size_t size() const noexcept { return pipelines_.size(); }
  const Context& context() const noexcept { return context_; }

 private:
  struct Key {
    std::string shader;
    std::vector<SpecConstant> constants;
    auto operator<=>(const Key&) const = default;
  };
  std::unique_ptr<ComputePipeline> build(const KernelSignature& signature,
                                         std::span<const SpecConstant> constants) const;

  const Context& context_;
  std::map<Key, std::unique_ptr<ComputePipeline>> pipelines_;
};

}  // namespace e2egs::engine
