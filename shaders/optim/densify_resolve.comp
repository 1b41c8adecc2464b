#version 460
// Densify, pass 2: the capacity rule. After pruning, `capacity - survivors` slots are free; the
// growth candidates (clone or split, each +1 Gaussian) take them in source index order, ranked by
// the exclusive scan of pass 1's flags. Candidates beyond the budget are kept unchanged. Index
// order rather than a ranking by gradient: a sort would cost more than the whole step and the
// outcome changes little, since the capacity binds only for a few densify steps.
// Writes the final decisions, the output counts to scan, and counts clones, splits and denials.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_RESOLVE_BINDING_DECISIONS) buffer Decisions { uint decisions[]; };
layout(std430, binding = OPTIM_RESOLVE_BINDING_GROW_RANKS) readonly buffer GrowRanks { uint grow_ranks[]; };
layout(std430, binding = OPTIM_RESOLVE_BINDING_OUTPUT_COUNTS) writeonly buffer OutputCounts { uint output_counts[]; };
layout(std430, binding = OPTIM_RESOLVE_BINDING_COUNTERS) buffer Counters { uint counters[]; };
layout(push_constant) uniform Push { DensifyPush pc; };

void main() {
  const uint i = optim_gaussian_index();
  const bool in_range = i < pc.count;
  uint decision = in_range ? decisions[i] : OPTIM_DECISION_KEEP;
  bool denied = false;
  if (decision >= OPTIM_DECISION_CLONE) {
    // count - pruned <= count <= capacity: no underflow.
    const uint budget = pc.capacity - (pc.count - counters[OPTIM_COUNTER_PRUNED]);
    if (grow_ranks[i] >= budget) {
      decision = OPTIM_DECISION_KEEP;
      denied = true;
      decisions[i] = decision;
    }
  }
  if (in_range) output_counts[i] = OPTIM_OUTPUTS_OF(decision);
  const uint cloned = subgroupAdd(decision == OPTIM_DECISION_CLONE ? 1u : 0u);
  const uint split = subgroupAdd(decision == OPTIM_DECISION_SPLIT ? 1u : 0u);
  const uint denials = subgroupAdd(denied ? 1u : 0u);
  if (subgroupElect()) {
    if (cloned > 0u) atomicAdd(counters[OPTIM_COUNTER_CLONED], cloned);
    if (split > 0u) atomicAdd(counters[OPTIM_COUNTER_SPLIT], split);
    if (denials > 0u) atomicAdd(counters[OPTIM_COUNTER_DENIED], denials);
  }
}
