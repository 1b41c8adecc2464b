#version 460
// [begin, end) of every tile's entries in the tile-sorted intersection list. Tiles without
// entries keep the range the host zero-filled.
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_shared.h"
#include "common/compute.glsl"

layout(local_size_x = SPLAT_WORKGROUP_SIZE) in;
layout(std430, binding = SPLAT_RANGES_BINDING_TILE_KEYS) readonly buffer TileKeys { uint tile_keys[]; };
layout(std430, binding = SPLAT_RANGES_BINDING_RANGES) buffer Ranges { TileRange ranges[]; };
layout(push_constant) uniform Push { SplatCameraPush pc; };  // gaussian_count holds the entry count

void main() {
  const uint j = linear_group_id() * SPLAT_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  const uint count = pc.gaussian_count;
  if (j >= count) return;
  const uint tile = tile_keys[j];
  if (j == 0u || tile_keys[j - 1u] != tile) ranges[tile].begin = j;
  if (j + 1u == count || tile_keys[j + 1u] != tile) ranges[tile].end = j + 1u;
}
