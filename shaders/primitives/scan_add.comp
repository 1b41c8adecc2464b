#version 460
// Adds each block's scanned offset to the block's elements (second half of a multi-level scan).
#extension GL_GOOGLE_include_directive : require

#include "primitives/scan_shared.h"
#include "common/compute.glsl"

layout(local_size_x = SCAN_WORKGROUP_SIZE) in;
layout(std430, binding = SCAN_ADD_BINDING_DATA) buffer Data { uint values[]; };
layout(std430, binding = SCAN_ADD_BINDING_BLOCK_OFFSETS) readonly buffer Offsets { uint block_offsets[]; };
layout(push_constant) uniform Push { ScanPush pc; };

void main() {
  const uint block = linear_group_id();
  if (block >= pc.block_count || block == 0) return;  // block 0 has offset 0
  const uint offset = block_offsets[block];
  const uint base = block * SCAN_BLOCK_ELEMENTS;
  for (uint i = 0; i < SCAN_ITEMS_PER_THREAD; ++i) {
    const uint index = base + i * SCAN_WORKGROUP_SIZE + gl_LocalInvocationIndex;
    if (index < pc.count) values[index] += offset;
  }
}
