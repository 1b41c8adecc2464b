#version 460
// M before normalisation (see edge_shared.h): S on the kept pixels; a pixel that closing added
// takes the largest S of the kept pixels in its (2r+1)^2 neighbourhood; 0 off the support.
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_FILL_BINDING_SMOOTHED) readonly buffer Smoothed { float smoothed[]; };
layout(std430, binding = EDGE_FILL_BINDING_KEPT) readonly buffer Kept { uint kept[]; };
layout(std430, binding = EDGE_FILL_BINDING_SUPPORT) readonly buffer Support { uint support[]; };
layout(std430, binding = EDGE_FILL_BINDING_MAP) writeonly buffer Map { float map[]; };
layout(push_constant) uniform Push { EdgeFillPush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.width * pc.height) return;
  if (kept[index] != 0u) {
    map[index] = smoothed[index];
    return;
  }
  if (support[index] == 0u) {
    map[index] = 0.0;
    return;
  }
  const int x = int(index % pc.width);
  const int y = int(index / pc.width);
  const int r = int(pc.radius);
  float best = 0.0;
  for (int j = max(0, y - r); j <= min(int(pc.height) - 1, y + r); ++j)
    for (int i = max(0, x - r); i <= min(int(pc.width) - 1, x + r); ++i) {
      const uint k = uint(j) * pc.width + uint(i);
      if (kept[k] != 0u) best = max(best, smoothed[k]);
    }
  map[index] = best;
}
