#version 460
// counts[j] = tiles touched by the j-th Gaussian in depth order (the input of the offsets scan).
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_shared.h"
#include "common/compute.glsl"

layout(local_size_x = SPLAT_WORKGROUP_SIZE) in;
layout(std430, binding = SPLAT_GATHER_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_GATHER_BINDING_DEPTH_ORDER) readonly buffer DepthOrder { uint depth_order[]; };
layout(std430, binding = SPLAT_GATHER_BINDING_COUNTS) writeonly buffer Counts { uint counts[]; };
layout(push_constant) uniform Push { SplatCameraPush pc; };

void main() {
  const uint j = linear_group_id() * SPLAT_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (j >= pc.gaussian_count) return;
  counts[j] = projected[depth_order[j]].tiles_touched;
}
