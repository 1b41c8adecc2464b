#version 460
// Patch score C(P) = max over t of the population variance of D[t] over the p x p patch P, and
// its peak, the largest D[t] in P (see edge_shared.h). One thread per patch, two passes per t:
// the mean (and the peak) first, then the mean squared deviation from it (no E[x^2] - E[x]^2
// cancellation), both as Kahan-compensated float sums so that the error does not grow with p^2.
// A workgroup per patch with shared-memory reductions was ~80x slower on lavapipe (250 ms against
// 3 ms at 346x260), where each barrier is costly.
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_PATCH_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_VARIANCE_BINDING_DIFFS) readonly buffer Diffs { float diffs[]; };
layout(std430, binding = EDGE_VARIANCE_BINDING_ORIGINS) readonly buffer Origins { uint origins[]; };
layout(std430, binding = EDGE_VARIANCE_BINDING_SCORES) writeonly buffer Scores { float scores[]; };
layout(std430, binding = EDGE_VARIANCE_BINDING_PEAKS) writeonly buffer Peaks { float peaks[]; };
layout(push_constant) uniform Push { EdgePatchPush pc; };

// Kahan step: sum + v with the lost low-order part carried in c.
void kahan_add(inout float sum, inout float c, float v) {
  const float y = v - c;
  const float t = sum + y;
  c = (t - sum) - y;
  sum = t;
}

void main() {
  const uint patch_index = linear_group_id() * EDGE_PATCH_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (patch_index >= pc.columns * pc.rows) return;
  const uint row = patch_index / pc.columns;
  const uint x0 = origins[patch_index - row * pc.columns];
  const uint y0 = origins[pc.columns + row];
  const uint p = pc.patch_size;
  const float n = float(p * p);
  const uint pixels = pc.width * pc.height;
  float best = 0.0, peak = 0.0;
  for (uint t = 0; t < pc.diffs; ++t) {
    const uint origin = t * pixels + y0 * pc.width + x0;
    float s = 0.0, cs = 0.0;
    for (uint j = 0; j < p; ++j)
      for (uint i = 0; i < p; ++i) {
        const float d = diffs[origin + j * pc.width + i];
        kahan_add(s, cs, d);
        peak = max(peak, d);
      }
    const float mean = s / n;
    float q = 0.0, cq = 0.0;
    for (uint j = 0; j < p; ++j)
      for (uint i = 0; i < p; ++i) {
        const float d = diffs[origin + j * pc.width + i] - mean;
        kahan_add(q, cq, d * d);
      }
    // max() could drop a NaN: keep it, so that a non-finite score reaches the host check.
    const float variance = q / n;
    best = (variance > best || variance != variance) ? variance : best;
  }
  scores[patch_index] = best;
  peaks[patch_index] = peak;
}
