#version 460
// Vertical pass of the separable square dilation (max, outside 0) or erosion (min, outside 1) of a
// 0/1 mask over 2 radius + 1 pixels (see edge_shared.h).
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_MORPH_BINDING_INPUT) readonly buffer Input { uint src[]; };
layout(std430, binding = EDGE_MORPH_BINDING_OUTPUT) writeonly buffer Output { uint dst[]; };
layout(push_constant) uniform Push { EdgeMorphPush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.width * pc.height) return;
  const int c = int(index / pc.width);
  const int r = int(pc.radius);
  const bool dilate = pc.dilate != 0u;
  uint acc = src[index];
  for (int i = -r; i <= r; ++i) {
    const int j = c + i;
    const uint v = (j < 0 || j >= int(pc.height)) ? (dilate ? 0u : 1u) : src[uint(int(index) + i * int(pc.width))];
    acc = dilate ? max(acc, v) : min(acc, v);
  }
  dst[index] = acc;
}
