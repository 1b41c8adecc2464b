#version 460
// Patch score C(P) = max over t of the population variance of D[t] over the p x p patch P (see
// edge_shared.h). One workgroup per patch; per t, two passes over the patch in shared memory:
// the mean first, then the mean squared deviation from it (no E[x^2] - E[x]^2 cancellation).
// Float sums of at most p^2 / 256 values per thread, then a subgroup and a workgroup sum.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_PATCH_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_VARIANCE_BINDING_DIFFS) readonly buffer Diffs { float diffs[]; };
layout(std430, binding = EDGE_VARIANCE_BINDING_ORIGINS) readonly buffer Origins { uint origins[]; };
layout(std430, binding = EDGE_VARIANCE_BINDING_SCORES) writeonly buffer Scores { float scores[]; };
layout(push_constant) uniform Push { EdgePatchPush pc; };

shared float partial[EDGE_PATCH_WORKGROUP_SIZE];  // one per subgroup (subgroups have >= 1 lane)

// Sum of every thread's `v` over the workgroup: subgroupAdd, then the subgroup sums in order from
// shared memory (two barriers: lavapipe pays dearly for each one); all threads get it.
float workgroup_sum(float v) {
  const float s = subgroupAdd(v);
  if (subgroupElect()) partial[gl_SubgroupID] = s;
  barrier();
  float total = 0.0;
  for (uint i = 0; i < gl_NumSubgroups; ++i) total += partial[i];
  barrier();  // partial is reused by the next call
  return total;
}

void main() {
  const uint patch_index = linear_group_id();
  if (patch_index >= pc.columns * pc.rows) return;  // uniform per workgroup
  const uint row = patch_index / pc.columns;
  const uint x0 = origins[patch_index - row * pc.columns];
  const uint y0 = origins[pc.columns + row];
  const uint p = pc.patch_size;
  const uint n = p * p;
  const uint pixels = pc.width * pc.height;
  float best = 0.0;
  for (uint t = 0; t < pc.diffs; ++t) {
    const uint plane = t * pixels + y0 * pc.width + x0;
    float s = 0.0;
    for (uint k = gl_LocalInvocationIndex; k < n; k += EDGE_PATCH_WORKGROUP_SIZE)
      s += diffs[plane + (k / p) * pc.width + k % p];
    const float mean = workgroup_sum(s) / float(n);
    float q = 0.0;
    for (uint k = gl_LocalInvocationIndex; k < n; k += EDGE_PATCH_WORKGROUP_SIZE) {
      const float d = diffs[plane + (k / p) * pc.width + k % p] - mean;
      q += d * d;
    }
    // max() would drop a NaN: keep it, so that a non-finite score reaches the host check.
    const float variance = workgroup_sum(q) / float(n);
    best = (variance > best || variance != variance) ? variance : best;
  }
  if (gl_LocalInvocationIndex == 0) scores[patch_index] = best;
}
