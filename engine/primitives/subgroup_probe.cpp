#include "engine/primitives/subgroup_probe.hpp"

#include "engine/commands.hpp"
#include "engine/error.hpp"

#include <fmt/format.h>

#include <vector>

namespace e2egs::engine {

static_assert(SUBGROUP_PROBE_MAX_WORKGROUP_SIZE == kMaxWorkgroupInvocations);

std::vector<shared::SubgroupProbeRecord> probe_subgroups(PipelineCache& cache, uint32_t workgroup_size,
                                                         uint32_t workgroups) {
  const Context& context = cache.context();
  const SpecConstant constants[] = {{SUBGROUP_PROBE_WORKGROUP_SIZE_CONSTANT_ID, workgroup_size}};
  const ComputePipeline& pipeline = cache.get({"primitives/subgroup_probe", 1, 0}, constants);
  const size_t count = size_t{workgroup_size} * workgroups;
  Buffer records = device_buffer<shared::SubgroupProbeRecord>(context, count, "subgroup probe records");
  CommandBatch batch(context);
  batch.fill(BufferRange(records), 0xFFFFFFFFu);  // a record no invocation wrote fails every check
  batch.barrier();
  const BufferRange bindings[] = {BufferRange(records)};
  batch.dispatch(pipeline, bindings, {}, Groups{workgroups, 1, 1});
  batch.barrier();
  batch.submit_and_wait();
  return download<shared::SubgroupProbeRecord>(context, records, count);
}

std::string subgroup_layout_error(std::span<const shared::SubgroupProbeRecord> records, uint32_t workgroup_size,
                                  uint32_t subgroup_size) {
  if (workgroup_size == 0 || records.size() % workgroup_size != 0)
    return fmt::format("{} records do not fill workgroups of {} invocations", records.size(), workgroup_size);
  if (subgroup_size == 0) return "no subgroup size to compare against";
  const uint32_t expected_subgroups = (workgroup_size + subgroup_size - 1) / subgroup_size;
  // The last subgroup of a workgroup that is not a multiple of the size runs the remainder.
  const uint32_t remainder = workgroup_size % subgroup_size;
  for (size_t begin = 0; begin < records.size(); begin += workgroup_size) {
    std::vector<bool> seen(size_t{expected_subgroups} * subgroup_size, false);
    for (size_t i = begin; i < begin + workgroup_size; ++i) {
      const shared::SubgroupProbeRecord& r = records[i];
      const size_t local = i - begin;
      if (r.subgroup_size != subgroup_size)
        return fmt::format("invocation {} sees gl_SubgroupSize {} where {} was expected", local, r.subgroup_size,
                           subgroup_size);
      const bool last = r.subgroup_id + 1 == expected_subgroups;
      const uint32_t lanes = last && remainder != 0 ? remainder : subgroup_size;
      if (r.ballot_lanes != lanes || r.added_lanes != lanes)
        return fmt::format("invocation {} runs in a subgroup of {} active lanes (by ballot; {} by subgroupAdd) "
                           "where gl_SubgroupSize is {}",
                           local, r.ballot_lanes, r.added_lanes, r.subgroup_size);
      if (r.num_subgroups != expected_subgroups)
        return fmt::format("invocation {} sees gl_NumSubgroups {} where {} subgroups of {} lanes make the workgroup",
                           local, r.num_subgroups, expected_subgroups, subgroup_size);
      if (r.subgroup_id >= expected_subgroups || r.invocation_id >= subgroup_size)
        return fmt::format("invocation {} has gl_SubgroupID {} and gl_SubgroupInvocationID {}, outside {} x {}",
                           local, r.subgroup_id, r.invocation_id, expected_subgroups, subgroup_size);
      const size_t slot = size_t{r.subgroup_id} * subgroup_size + r.invocation_id;
      if (seen[slot])
        return fmt::format("two invocations share gl_SubgroupID {} and gl_SubgroupInvocationID {}", r.subgroup_id,
                           r.invocation_id);
      seen[slot] = true;
    }
  }
  return {};
}

std::string subgroup_layout_failure(const DeviceInfo& info, uint32_t workgroup_size, const std::string& error) {
  return fmt::format(
      "device {} ({}) cannot run the engine's kernels: in a workgroup of {} invocations, {}; the scans, sorts "
      "and gradient sums need subgroups of the reported {} lanes{}",
      info.index, info.name, workgroup_size, error, info.subgroup_size,
      info.subgroup_size_control ? ", which the pipelines require of the driver"
                                 : " (the device offers no VK_EXT_subgroup_size_control to require them)");
}

void check_subgroup_layout(PipelineCache& cache) {
  const DeviceInfo& info = cache.context().info();
  // The largest workgroup has the most subgroups to get wrong; smaller ones are formed alike.
  const uint32_t workgroup_size = SUBGROUP_PROBE_MAX_WORKGROUP_SIZE;
  const auto records = probe_subgroups(cache, workgroup_size, 2);
  const std::string error = subgroup_layout_error(records, workgroup_size, info.subgroup_size);
  if (!error.empty()) throw EngineError(subgroup_layout_failure(info, workgroup_size, error));
}

}  // namespace e2egs::engine
