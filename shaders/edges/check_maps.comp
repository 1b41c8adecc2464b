#version 460
// Flags of the input event maps (see edge_shared.h): any non-zero value, any non-finite value.
// One atomicOr per workgroup; the host zeroes the flags first.
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_CHECK_BINDING_MAPS) readonly buffer Maps { float maps[]; };
layout(std430, binding = EDGE_CHECK_BINDING_FLAGS) buffer Flags { uint flags; };
layout(push_constant) uniform Push { EdgeCheckPush pc; };

shared uint group_flags;

void main() {
  if (gl_LocalInvocationIndex == 0) group_flags = 0u;
  barrier();
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  uint f = 0u;
  if (index < pc.count) {
    const float v = maps[index];
    if (v != 0.0) f |= EDGE_CHECK_NONZERO;
    // Exponent all ones: inf or NaN (a bit test, immune to fast-math folding of isnan).
    if ((floatBitsToUint(v) & 0x7F800000u) == 0x7F800000u) f |= EDGE_CHECK_NONFINITE;
  }
  if (f != 0u) atomicOr(group_flags, f);
  barrier();
  if (gl_LocalInvocationIndex == 0 && group_flags != 0u) atomicOr(flags, group_flags);
}
