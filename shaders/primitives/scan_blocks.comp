#version 460
// Exclusive scan of one block of SCAN_BLOCK_ELEMENTS per workgroup; also writes the block total.
// Input and output may be the same buffer: a block is read whole before it is written.
#extension GL_GOOGLE_include_directive : require

#include "primitives/scan_shared.h"
#define WORKGROUP_SCAN_SIZE SCAN_WORKGROUP_SIZE
#include "common/compute.glsl"
#include "common/workgroup_scan.glsl"

layout(local_size_x = SCAN_WORKGROUP_SIZE) in;
layout(std430, binding = SCAN_BINDING_INPUT) readonly buffer Input { uint input_values[]; };
layout(std430, binding = SCAN_BINDING_OUTPUT) writeonly buffer Output { uint output_values[]; };
layout(std430, binding = SCAN_BINDING_BLOCK_SUMS) writeonly buffer BlockSums { uint block_sums[]; };
layout(push_constant) uniform Push { ScanPush pc; };

shared uint s_block[SCAN_BLOCK_ELEMENTS];

void main() {
  const uint block = linear_group_id();
  if (block >= pc.block_count) return;  // uniform across the workgroup
  const uint base = block * SCAN_BLOCK_ELEMENTS;

  // Coalesced load; each invocation then owns SCAN_ITEMS_PER_THREAD consecutive elements.
  for (uint i = 0; i < SCAN_ITEMS_PER_THREAD; ++i) {
    const uint local_index = i * SCAN_WORKGROUP_SIZE + gl_LocalInvocationIndex;
    const uint index = base + local_index;
    s_block[local_index] = index < pc.count ? input_values[index] : 0u;
  }
  barrier();

  const uint first = subgroup_ordered_index() * SCAN_ITEMS_PER_THREAD;
  uint running[SCAN_ITEMS_PER_THREAD];
  uint thread_sum = 0;
  for (uint i = 0; i < SCAN_ITEMS_PER_THREAD; ++i) {
    running[i] = thread_sum;
    thread_sum += s_block[first + i];
  }
  uint block_total;
  const uint thread_prefix = workgroup_exclusive_add(thread_sum, block_total);
  for (uint i = 0; i < SCAN_ITEMS_PER_THREAD; ++i) s_block[first + i] = thread_prefix + running[i];
  barrier();

  for (uint i = 0; i < SCAN_ITEMS_PER_THREAD; ++i) {
    const uint local_index = i * SCAN_WORKGROUP_SIZE + gl_LocalInvocationIndex;
    const uint index = base + local_index;
    if (index < pc.count) output_values[index] = s_block[local_index];
  }
  if (gl_LocalInvocationIndex == 0) block_sums[block] = block_total;
}
