#pragma once
// Checks that a device runs the subgroups the kernels are built for: full subgroups of
// DeviceInfo::subgroup_size lanes, numbered 0..gl_NumSubgroups-1. Some drivers run fewer active
// lanes than gl_SubgroupSize reports (Intel's, unless the pipeline requires a size through
// VK_EXT_subgroup_size_control), and then every workgroup scan, sort and gradient sum would be
// silently wrong. PipelineCache runs the check once, before it builds any kernel.

#include "engine/pipeline.hpp"
#include "shaders/primitives/subgroup_probe_shared.h"

#include <span>
#include <string>
#include <vector>

namespace e2egs::engine {

// What the probe kernel recorded, one record per invocation of `workgroups` workgroups of
// `workgroup_size` invocations (1-D).
std::vector<shared::SubgroupProbeRecord> probe_subgroups(PipelineCache& cache, uint32_t workgroup_size,
                                                         uint32_t workgroups);

// Why `records` (workgroups of `workgroup_size` invocations, in dispatch order) do not describe
// full subgroups of `subgroup_size` lanes; empty when they do.
std::string subgroup_layout_error(std::span<const shared::SubgroupProbeRecord> records, uint32_t workgroup_size,
                                  uint32_t subgroup_size);

// The error check_subgroup_layout throws for `error` (subgroup_layout_error's) on `info`'s device.
std::string subgroup_layout_failure(const DeviceInfo& info, uint32_t workgroup_size, const std::string& error);

// Probes two workgroups of the largest size any kernel uses; throws EngineError naming the device and what it
// runs when they are not what the kernels assume.
void check_subgroup_layout(PipelineCache& cache);

}  // namespace e2egs::engine
