#version 460
// Every invocation writes what it sees of its subgroup to records[workgroup * size + local index].
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "primitives/subgroup_probe_shared.h"

layout(local_size_x_id = SUBGROUP_PROBE_WORKGROUP_SIZE_CONSTANT_ID) in;
layout(std430, binding = SUBGROUP_PROBE_BINDING_RECORDS) writeonly buffer Records { SubgroupProbeRecord records[]; };

void main() {
  SubgroupProbeRecord r;
  r.subgroup_size = gl_SubgroupSize;
  r.num_subgroups = gl_NumSubgroups;
  r.subgroup_id = gl_SubgroupID;
  r.invocation_id = gl_SubgroupInvocationID;
  r.ballot_lanes = subgroupBallotBitCount(subgroupBallot(true));
  r.added_lanes = subgroupAdd(1u);
  records[gl_WorkGroupID.x * gl_WorkGroupSize.x + gl_LocalInvocationIndex] = r;
}
