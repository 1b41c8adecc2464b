#version 460
// Densify, pass 1: what each source Gaussian wants, before the capacity is applied.
//   prune: a non-finite parameter, opacity_logit < logit(min_opacity), max log-scale above the
//          world limit, or max screen radius above its limit; a pruned Gaussian never grows.
//   grow:  seen at least once and average gradient >= threshold, tested as
//          sum >= threshold * count (a float product is exact-rounded, a GPU division is not);
//          clone when max log-scale <= log(percent_dense * extent), split otherwise.
// Writes the decision, a 0/1 growth flag for the rank scan, and counts the pruned.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_CLASSIFY_BINDING_PARAMS) readonly buffer Params { vec4 params[]; };
layout(std430, binding = OPTIM_CLASSIFY_BINDING_STATS) readonly buffer Stats { GaussianStats stats[]; };
layout(std430, binding = OPTIM_CLASSIFY_BINDING_DECISIONS) writeonly buffer Decisions { uint decisions[]; };
layout(std430, binding = OPTIM_CLASSIFY_BINDING_GROW_FLAGS) writeonly buffer GrowFlags { uint grow_flags[]; };
layout(std430, binding = OPTIM_CLASSIFY_BINDING_COUNTERS) buffer Counters { uint counters[]; };
layout(push_constant) uniform Push { DensifyPush pc; };

uint classify(uint i) {
  const uint base = i * OPTIM_VEC4_PER_GAUSSIAN;
  const vec4 p0 = params[base], p1 = params[base + 1], p2 = params[base + 2];
  if (!all_finite(p0) || !all_finite(p1) || !all_finite(p2)) return OPTIM_DECISION_PRUNE;
  const float max_log_scale = max(p0.w, max(p1.x, p1.y));
  const GaussianStats s = stats[i];
  if (p2.z < pc.prune_opacity_logit || max_log_scale > pc.max_world_log_scale ||
      (pc.max_screen_radius > 0u && s.max_radius > pc.max_screen_radius))
    return OPTIM_DECISION_PRUNE;
  const bool grows = s.visible_count > 0u && s.gradient_norm_sum >= pc.gradient_threshold * float(s.visible_count);
  if (!grows) return OPTIM_DECISION_KEEP;
  return max_log_scale <= pc.clone_log_scale ? OPTIM_DECISION_CLONE : OPTIM_DECISION_SPLIT;
}

void main() {
  const uint i = optim_gaussian_index();
  const bool in_range = i < pc.count;
  const uint decision = in_range ? classify(i) : OPTIM_DECISION_KEEP;
  if (in_range) {
    decisions[i] = decision;
    grow_flags[i] = decision >= OPTIM_DECISION_CLONE ? 1u : 0u;
  }
  const uint pruned = subgroupAdd(decision == OPTIM_DECISION_PRUNE ? 1u : 0u);
  if (subgroupElect() && pruned > 0u) atomicAdd(counters[OPTIM_COUNTER_PRUNED], pruned);
}
