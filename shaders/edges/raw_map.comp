#version 460
// M_raw before normalisation, without scattering (see edge_shared.h): each pixel takes
// R = max_t D[t] at itself (0 unless R > gate, the pixel gate), finds the patches covering it from the origin lists, [k * stride,
// k * stride + p) on the stride grid plus the border-aligned origin when there is one, and keeps
// the largest R / sqrt(score) among the edge patches (the quietest covering edge patch wins).
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_RAW_BINDING_SCORES) readonly buffer Scores { float scores[]; };
layout(std430, binding = EDGE_RAW_BINDING_ORIGINS) readonly buffer Origins { uint origins[]; };
layout(std430, binding = EDGE_RAW_BINDING_RAW) writeonly buffer Raw { float raw[]; };
layout(std430, binding = EDGE_RAW_BINDING_DIFFS) readonly buffer Diffs { float diffs[]; };
layout(push_constant) uniform Push { EdgePatchPush pc; };

// Indices [lo, hi] of the grid origins covering coordinate c (empty when lo > hi), and whether
// the border-aligned origin (index `regular`, stored at origins[base + regular]) covers it too.
void covering(uint c, uint base, uint regular, uint total, out uint lo, out uint hi, out bool extra) {
  lo = c >= pc.patch_size ? (c - pc.patch_size) / pc.stride + 1u : 0u;  // first k: k s + p > c
  hi = min(c / pc.stride, regular - 1u);                                // last k: k s <= c
  extra = total > regular && origins[base + regular] <= c;              // it ends at the border
}

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.width * pc.height) return;
  const uint x = index % pc.width;
  const uint y = index / pc.width;
  uint cx0, cx1, cy0, cy1;
  bool ex, ey;
  covering(x, 0u, pc.regular_columns, pc.columns, cx0, cx1, ex);
  covering(y, pc.columns, pc.regular_rows, pc.rows, cy0, cy1, ey);
  const uint cx_end = ex ? pc.regular_columns : cx1;  // the extra column follows the grid ones
  const uint cy_end = ey ? pc.regular_rows : cy1;
  const uint pixels = pc.width * pc.height;
  float response = 0.0;
  for (uint t = 0; t < pc.diffs; ++t) response = max(response, diffs[t * pixels + index]);
  if (!(response > pc.gate)) response = 0.0;
  float best = 0.0;
  for (uint r = cy0; r <= cy_end; ++r) {
    if (r > cy1 && r != pc.regular_rows) continue;
    for (uint c = cx0; c <= cx_end; ++c) {
      if (c > cx1 && c != pc.regular_columns) continue;
      const float s = scores[r * pc.columns + c];
      if (s > pc.tau) best = max(best, response / sqrt(s));
    }
  }
  raw[index] = best;
}
