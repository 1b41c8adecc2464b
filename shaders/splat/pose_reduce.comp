#version 460
// Sums the per-Gaussian pose-gradient shares (6 planes) into one 6-vector, one workgroup per
// component, in a fixed order (strided partial sums, then a tree): the same inputs always give
// the same bits, whatever the scheduling.
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_backward_shared.h"

layout(local_size_x = SPLAT_POSE_WORKGROUP_SIZE) in;
layout(std430, binding = SPLAT_POSE_BINDING_TERMS) readonly buffer Terms { float terms[]; };
layout(std430, binding = SPLAT_POSE_BINDING_OUT) buffer Out { float pose_gradient[]; };
layout(push_constant) uniform Push { PoseReducePush pc; };

shared float s_sum[SPLAT_POSE_WORKGROUP_SIZE];

void main() {
  const uint component = gl_WorkGroupID.x;
  const uint t = gl_LocalInvocationIndex;
  const uint n = pc.gaussian_count;
  float sum = 0.0;
  for (uint i = t; i < n; i += SPLAT_POSE_WORKGROUP_SIZE) sum += terms[component * n + i];
  s_sum[t] = sum;
  barrier();
  for (uint half_size = SPLAT_POSE_WORKGROUP_SIZE / 2; half_size > 0; half_size /= 2) {
    if (t < half_size) s_sum[t] += s_sum[t + half_size];
    barrier();
  }
  if (t == 0) pose_gradient[pc.out_offset + component] = s_sum[0];
}
