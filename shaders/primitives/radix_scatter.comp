#version 460
// Stable scatter of one tile for one radix pass. Each invocation owns RADIX_ITEMS_PER_THREAD
// consecutive pairs in subgroup order, so "earlier invocation, then earlier item" is input order.
#extension GL_GOOGLE_include_directive : require

#include "primitives/radix_sort_shared.h"
#define WORKGROUP_SCAN_SIZE RADIX_WORKGROUP_SIZE
#include "common/compute.glsl"
#include "common/workgroup_scan.glsl"
#include "primitives/radix_digits.glsl"

layout(local_size_x = RADIX_WORKGROUP_SIZE) in;
layout(std430, binding = RADIX_SCATTER_BINDING_KEYS_IN) readonly buffer KeysIn { uint keys_in[]; };
layout(std430, binding = RADIX_SCATTER_BINDING_VALUES_IN) readonly buffer ValuesIn { uint values_in[]; };
layout(std430, binding = RADIX_SCATTER_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = RADIX_SCATTER_BINDING_KEYS_OUT) writeonly buffer KeysOut { uint keys_out[]; };
layout(std430, binding = RADIX_SCATTER_BINDING_VALUES_OUT) writeonly buffer ValuesOut { uint values_out[]; };
layout(push_constant) uniform Push { RadixPush pc; };

shared uint s_tile_offsets[RADIX_BINS];

void main() {
  const uint tile = linear_group_id();
  if (tile >= pc.tile_count) return;
  if (gl_LocalInvocationIndex < RADIX_BINS)
    s_tile_offsets[gl_LocalInvocationIndex] = offsets[gl_LocalInvocationIndex * pc.tile_count + tile];

  const uint first = tile * RADIX_TILE_ELEMENTS + subgroup_ordered_index() * RADIX_ITEMS_PER_THREAD;
  uint keys[RADIX_ITEMS_PER_THREAD];
  PackedDigits mine = PackedDigits(uvec4(0), uvec4(0));
  for (uint i = 0; i < RADIX_ITEMS_PER_THREAD; ++i) {
    const uint index = first + i;
    keys[i] = index < pc.count ? keys_in[index] : 0u;
    if (index < pc.count) {
      const PackedDigits one = packed_digit_one((keys[i] >> pc.shift) & pc.digit_mask);
      mine.low += one.low;
      mine.high += one.high;
    }
  }
  // Ranks of this invocation's first item of each digit within the tile.
  PackedDigits rank;
  rank.low = workgroup_exclusive_add4(mine.low);
  rank.high = workgroup_exclusive_add4(mine.high);  // its barriers also publish s_tile_offsets

  for (uint i = 0; i < RADIX_ITEMS_PER_THREAD; ++i) {
    const uint index = first + i;
    if (index >= pc.count) break;
    const uint digit = (keys[i] >> pc.shift) & pc.digit_mask;
    const uint destination = s_tile_offsets[digit] + packed_digit_get(rank, digit);
    keys_out[destination] = keys[i];
    values_out[destination] = values_in[index];
    const PackedDigits one = packed_digit_one(digit);
    rank.low += one.low;
    rank.high += one.high;
  }
}
