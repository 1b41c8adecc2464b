#version 460
// Per-tile digit counts for one radix pass.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "primitives/radix_sort_shared.h"
#include "common/compute.glsl"
#include "primitives/radix_digits.glsl"

layout(local_size_x = RADIX_WORKGROUP_SIZE) in;
layout(std430, binding = RADIX_HIST_BINDING_KEYS) readonly buffer Keys { uint keys[]; };
layout(std430, binding = RADIX_HIST_BINDING_HISTOGRAM) writeonly buffer Histogram { uint histogram[]; };
layout(push_constant) uniform Push { RadixPush pc; };

shared uint s_counts[RADIX_BINS / 2];

void main() {
  const uint tile = linear_group_id();
  if (tile >= pc.tile_count) return;
  if (gl_LocalInvocationIndex < RADIX_BINS / 2) s_counts[gl_LocalInvocationIndex] = 0;
  barrier();

  PackedDigits mine = PackedDigits(uvec4(0), uvec4(0));
  const uint base = tile * RADIX_TILE_ELEMENTS;
  for (uint i = 0; i < RADIX_ITEMS_PER_THREAD; ++i) {
    const uint index = base + i * RADIX_WORKGROUP_SIZE + gl_LocalInvocationIndex;
    if (index < pc.count) {
      const PackedDigits one = packed_digit_one((keys[index] >> pc.shift) & pc.digit_mask);
      mine.low += one.low;
      mine.high += one.high;
    }
  }
  const uvec4 low = subgroupAdd(mine.low);
  const uvec4 high = subgroupAdd(mine.high);
  if (subgroupElect()) {
    for (uint w = 0; w < 4; ++w) {
      atomicAdd(s_counts[w], low[w]);
      atomicAdd(s_counts[w + 4], high[w]);
    }
  }
  barrier();
  if (gl_LocalInvocationIndex < RADIX_BINS) {
    const uint digit = gl_LocalInvocationIndex;
    const uint count = (s_counts[digit >> 1] >> ((digit & 1u) * 16u)) & 0xFFFFu;
    histogram[digit * pc.tile_count + tile] = count;
  }
}
