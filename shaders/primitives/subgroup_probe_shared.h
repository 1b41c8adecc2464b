#ifndef E2EGS_SHADERS_PRIMITIVES_SUBGROUP_PROBE_SHARED_H
#define E2EGS_SHADERS_PRIMITIVES_SUBGROUP_PROBE_SHARED_H
// What each invocation of a workgroup sees of its subgroup, for the engine to check before it
// builds any kernel that scans or sums across subgroups (engine/primitives/subgroup_probe.hpp).

#include "common/shared.h"

// The largest workgroup of any kernel (engine::kMaxWorkgroupInvocations).
#define SUBGROUP_PROBE_MAX_WORKGROUP_SIZE 256
#define SUBGROUP_PROBE_WORKGROUP_SIZE_CONSTANT_ID 0
#define SUBGROUP_PROBE_BINDING_RECORDS 0

SHARED_BEGIN
struct SubgroupProbeRecord {
  uint subgroup_size;   // gl_SubgroupSize
  uint num_subgroups;   // gl_NumSubgroups
  uint subgroup_id;     // gl_SubgroupID
  uint invocation_id;   // gl_SubgroupInvocationID
  uint ballot_lanes;    // subgroupBallotBitCount(subgroupBallot(true)): the lanes that run
  uint added_lanes;     // subgroupAdd(1): the same, counted by arithmetic
};
SHARED_END
SHARED_CHECK_SIZE(SubgroupProbeRecord, 24);
SHARED_CHECK_OFFSET(SubgroupProbeRecord, ballot_lanes, 16);

#endif
