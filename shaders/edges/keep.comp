#version 460
// kept = S > threshold (see edge_shared.h for how the threshold is rounded).
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_KEEP_BINDING_SMOOTHED) readonly buffer Smoothed { float smoothed[]; };
layout(std430, binding = EDGE_KEEP_BINDING_KEPT) writeonly buffer Kept { uint kept[]; };
layout(push_constant) uniform Push { EdgeKeepPush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.pixels) return;
  kept[index] = smoothed[index] > pc.threshold ? 1u : 0u;
}
