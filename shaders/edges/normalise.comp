#version 460
// v /= peak for every value when peak > 0, in place (see edge_shared.h); peak[0] comes from
// engine::Reduce MaxFloat over the same values.
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_NORMALISE_BINDING_DATA) buffer Data { float data[]; };
layout(std430, binding = EDGE_NORMALISE_BINDING_PEAK) readonly buffer Peak { float peak[]; };
layout(push_constant) uniform Push { EdgeNormalisePush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.count) return;
  const float m = peak[0];
  if (m > 0.0) data[index] = data[index] / m;
}
