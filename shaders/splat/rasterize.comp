#version 460
// Front-to-back compositing of each TILE x TILE tile: the tile's Gaussians are staged in shared
// memory TILE_PIXELS at a time; the workgroup stops when every pixel's transmittance would fall
// below 1e-4.
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_shared.h"
#include "splat/tile.glsl"

layout(local_size_x_id = SPLAT_TILE_CONSTANT_ID, local_size_y_id = SPLAT_TILE_CONSTANT_ID) in;
layout(std430, binding = SPLAT_RASTER_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_RASTER_BINDING_RANGES) readonly buffer Ranges { TileRange ranges[]; };
layout(std430, binding = SPLAT_RASTER_BINDING_ENTRY_IDS) readonly buffer EntryIds { uint entry_ids[]; };
layout(std430, binding = SPLAT_RASTER_BINDING_ENTRY_GAUSSIANS) readonly buffer EntryGaussians { uint entry_gaussians[]; };
layout(std430, binding = SPLAT_RASTER_BINDING_IMAGE) writeonly buffer Image { float image[]; };
layout(push_constant) uniform Push { SplatCameraPush pc; };

shared vec4 s_mean_opacity_depth[TILE_PIXELS];  // mean x, mean y, opacity, depth
shared vec4 s_conic_intensity[TILE_PIXELS];     // a, b, c, intensity
shared uint s_done_count;

void main() {
  const uvec2 pixel = gl_GlobalInvocationID.xy;
  const uint tile = gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x;
  const bool inside = pixel.x < pc.width && pixel.y < pc.height;
  const TileRange range = ranges[tile];
  const vec2 p = vec2(pixel);  // integer pixel coordinates are pixel centres

  float transmittance = 1.0, intensity = 0.0, depth = 0.0;
  uint last = range.begin;
  bool done = !inside;
  for (uint base = range.begin; base < range.end; base += TILE_PIXELS) {
    if (gl_LocalInvocationIndex == 0) s_done_count = 0;
    barrier();
    if (done) atomicAdd(s_done_count, 1u);
    const uint k = base + gl_LocalInvocationIndex;
    if (k < range.end) {
      const ProjectedGaussian g = projected[entry_gaussians[entry_ids[k]]];
      s_mean_opacity_depth[gl_LocalInvocationIndex] = vec4(g.mean_x, g.mean_y, g.opacity, g.depth);
      s_conic_intensity[gl_LocalInvocationIndex] = vec4(g.conic_a, g.conic_b, g.conic_c, g.intensity);
    }
    barrier();
    if (s_done_count == TILE_PIXELS) break;  // uniform: every invocation read the same count
    const uint batch = min(TILE_PIXELS, range.end - base);
    for (uint n = 0; n < batch && !done; ++n) {
      const vec4 mod = s_mean_opacity_depth[n];
      const vec4 ci = s_conic_intensity[n];
      const vec2 d = p - mod.xy;
      const float power = -0.5 * (ci.x * d.x * d.x + ci.z * d.y * d.y) - ci.y * d.x * d.y;
      if (power > 0.0) continue;
      const float alpha = min(float(SPLAT_MAX_ALPHA), mod.z * exp(power));
      if (alpha < float(SPLAT_MIN_ALPHA)) continue;
      const float next = transmittance * (1.0 - alpha);
      if (next < float(SPLAT_MIN_TRANSMITTANCE)) {
        done = true;
        break;
      }
      intensity += ci.w * alpha * transmittance;
      depth += mod.w * alpha * transmittance;
      transmittance = next;
      last = base + n + 1u;
    }
  }
  if (!inside) return;
  const uint pixels = pc.image_plane_stride;
  const uint index = pixel.y * pc.width + pixel.x;
  image[SPLAT_IMAGE_INTENSITY * pixels + index] = intensity + transmittance * pc.background;
  image[SPLAT_IMAGE_ALPHA * pixels + index] = 1.0 - transmittance;
  image[SPLAT_IMAGE_DEPTH * pixels + index] = depth;
  image[SPLAT_IMAGE_TRANSMITTANCE * pixels + index] = transmittance;
  image[SPLAT_IMAGE_LAST * pixels + index] = uintBitsToFloat(last);
}
