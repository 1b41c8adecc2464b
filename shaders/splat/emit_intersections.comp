#version 460
// One entry per tile a Gaussian touches, written in depth order so that a stable sort by tile id
// leaves every tile's list front to back. The sort carries the entry's emission index, not the
// Gaussian id: the backward pass stores gradients per emission index, where each Gaussian's
// entries are contiguous.
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_shared.h"
#include "common/compute.glsl"
#include "splat/gaussian_math.glsl"

layout(local_size_x = SPLAT_WORKGROUP_SIZE) in;
layout(std430, binding = SPLAT_EMIT_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_DEPTH_ORDER) readonly buffer DepthOrder { uint depth_order[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_TILE_KEYS) writeonly buffer TileKeys { uint tile_keys[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_ENTRY_IDS) writeonly buffer EntryIds { uint entry_ids[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_ENTRY_GAUSSIANS) writeonly buffer EntryGaussians { uint entry_gaussians[]; };
layout(std430, binding = SPLAT_EMIT_BINDING_ENTRY_BEGIN) writeonly buffer EntryBegin { uint entry_begin[]; };
layout(push_constant) uniform Push { SplatCameraPush pc; };

void main() {
  const uint j = linear_group_id() * SPLAT_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (j >= pc.gaussian_count) return;
  const uint id = depth_order[j];
  const ProjectedGaussian g = projected[id];
  entry_begin[id] = offsets[j];
  if (g.tiles_touched == 0u) return;
  // The same rectangle and ellipse test as project.comp's count, on the values it stored.
  const vec2 mean = vec2(g.mean_x, g.mean_y);
  const float r = float(g.radius);
  const ivec2 tile_min = clamp(ivec2(floor((mean - r) / float(TILE))), ivec2(0), ivec2(pc.tiles_x, pc.tiles_y));
  const ivec2 tile_max = clamp(ivec2(floor((mean + r) / float(TILE))) + 1, ivec2(0), ivec2(pc.tiles_x, pc.tiles_y));
  uint slot = offsets[j];
  const uint end = slot + g.tiles_touched;  // never past the count the scan reserved
  for (int ty = tile_min.y; ty < tile_max.y; ++ty)
    for (int tx = tile_min.x; tx < tile_max.x; ++tx) {
      if (slot == end || !ellipse_reaches_tile(mean, vec3(g.conic_a, g.conic_b, g.conic_c), g.opacity, tx, ty)) continue;
      tile_keys[slot] = uint(ty) * pc.tiles_x + uint(tx);
      entry_ids[slot] = slot;
      entry_gaussians[slot] = id;
      ++slot;
    }
}
