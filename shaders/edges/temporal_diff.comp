#version 460
// D[t - 1] = |B[t] - B[t - 1]| for every pixel and t = 1..T-1 (see edge_shared.h).
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_DIFF_BINDING_BLURRED) readonly buffer Blurred { float blurred[]; };
layout(std430, binding = EDGE_DIFF_BINDING_DIFFS) writeonly buffer Diffs { float diffs[]; };
layout(push_constant) uniform Push { EdgeDiffPush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.pixels * pc.diffs) return;
  diffs[index] = abs(blurred[index + pc.pixels] - blurred[index]);
}
