#version 460
// Grid-stride reduction: workgroup g writes one partial to output[output_offset + g].
// Float max propagates NaN (a NaN anywhere gives NaN); float sum propagates NaN and Inf as IEEE
// addition does. Order of summation is fixed by the dispatch, so results are reproducible.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_vote : require

#include "primitives/reduce_shared.h"
#include "common/compute.glsl"

layout(local_size_x = REDUCE_WORKGROUP_SIZE) in;
layout(constant_id = 0) const uint OP = REDUCE_OP_SUM_FLOAT;
layout(std430, binding = REDUCE_BINDING_INPUT) readonly buffer Input { uint input_bits[]; };
layout(std430, binding = REDUCE_BINDING_OUTPUT) writeonly buffer Output { uint output_bits[]; };
layout(push_constant) uniform Push { ReducePush pc; };

shared uint s_partials[REDUCE_WORKGROUP_SIZE / 4];
shared bool s_nan;

#define NEG_INF uintBitsToFloat(0xFF800000u)

void main() {
  const uint group = linear_group_id();
  const uint stride = gl_NumWorkGroups.x * gl_NumWorkGroups.y * REDUCE_WORKGROUP_SIZE;
  const bool is_float = OP == REDUCE_OP_SUM_FLOAT || OP == REDUCE_OP_MAX_FLOAT;
  const bool is_sum = OP == REDUCE_OP_SUM_FLOAT || OP == REDUCE_OP_SUM_UINT;

  float f = OP == REDUCE_OP_MAX_FLOAT ? NEG_INF : 0.0;
  uint u = 0;
  bool nan_seen = false;
  if (gl_LocalInvocationIndex == 0) s_nan = false;
  for (uint i = group * REDUCE_WORKGROUP_SIZE + gl_LocalInvocationIndex; i < pc.count; i += stride) {
    const uint bits = input_bits[i];
    if (is_float) {
      const float x = uintBitsToFloat(bits);
      if (is_sum) f += x;
      else if (isnan(x)) nan_seen = true;
      else f = max(f, x);
    } else {
      u = is_sum ? u + bits : max(u, bits);
    }
  }

  uint partial;
  if (is_float) {
    const float r = is_sum ? subgroupAdd(f) : subgroupMax(f);
    partial = floatBitsToUint(r);
    nan_seen = subgroupAny(nan_seen);
  } else {
    partial = is_sum ? subgroupAdd(u) : subgroupMax(u);
  }
  barrier();  // s_nan initialised
  if (subgroupElect()) {
    s_partials[gl_SubgroupID] = partial;
    if (nan_seen) s_nan = true;
  }
  barrier();
  if (gl_LocalInvocationIndex == 0) {
    float fr = uintBitsToFloat(s_partials[0]);
    uint ur = s_partials[0];
    for (uint s = 1; s < gl_NumSubgroups; ++s) {
      const uint b = s_partials[s];
      if (is_float) fr = is_sum ? fr + uintBitsToFloat(b) : max(fr, uintBitsToFloat(b));
      else ur = is_sum ? ur + b : max(ur, b);
    }
    if (is_float && !is_sum && s_nan) fr = uintBitsToFloat(0x7FC00000u);
    output_bits[pc.output_offset + group] = is_float ? floatBitsToUint(fr) : ur;
  }
}
