#version 460
// Per Gaussian: camera point, EWA 2D covariance, conic, radius, tiles touched (those of its
// radius's square its ellipse reaches), depth sort key.
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_shared.h"
#include "common/compute.glsl"
#include "splat/gaussian_math.glsl"

layout(local_size_x = SPLAT_WORKGROUP_SIZE) in;
layout(std430, binding = SPLAT_PROJECT_BINDING_GAUSSIANS) readonly buffer Gaussians { GaussianParams gaussians[]; };
layout(std430, binding = SPLAT_PROJECT_BINDING_PROJECTED) writeonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_PROJECT_BINDING_DEPTH_KEYS) writeonly buffer DepthKeys { uint depth_keys[]; };
layout(std430, binding = SPLAT_PROJECT_BINDING_DEPTH_ORDER) writeonly buffer DepthOrder { uint depth_order[]; };
layout(push_constant) uniform Push { SplatCameraPush pc; };

void cull(uint i) {
  projected[i] = ProjectedGaussian(0, 0, 0, 0, 0, 0, 0, 0, 0u, 0u, uint[2](0u, 0u));
  depth_keys[i] = SPLAT_CULLED_DEPTH_KEY;
}

void main() {
  const uint i = linear_group_id() * SPLAT_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (i >= pc.gaussian_count) return;
  depth_order[i] = i;
  const GaussianParams g = gaussians[i];
  const mat3 r_cw = camera_rotation(pc);
  const vec3 p = r_cw * vec3(g.mean_x, g.mean_y, g.mean_z) + camera_translation(pc);
  const vec4 q = vec4(g.rot_w, g.rot_x, g.rot_y, g.rot_z);
  const float q_norm = length(q);
  // NaN compares false: a non-finite Gaussian fails these tests and is culled.
  if (!(p.z >= SPLAT_NEAR_PLANE) || !(q_norm > 0.0) || any(isinf(p)) ||
      !(abs(g.opacity_logit) < 1e30) || !(abs(g.f_dc) < 1e30)) {
    cull(i);
    return;
  }
  const mat3 rotation = rotation_from_quaternion(q / q_norm);
  const vec3 scale = exp(vec3(g.log_scale_x, g.log_scale_y, g.log_scale_z));
  const mat3 m = r_cw * rotation * mat3(scale.x, 0, 0, 0, scale.y, 0, 0, 0, scale.z);
  const mat3 cov_camera = m * transpose(m);

  const vec2 lim = tangent_limits(pc);
  const float tx = clamp(p.x / p.z, -lim.x, lim.x) * p.z;
  const float ty = clamp(p.y / p.z, -lim.y, lim.y) * p.z;
  const float inv_z = 1.0 / p.z;
  // J as a 3x2 (columns are rows of J) keeps the product small.
  const mat3x2 jacobian = mat3x2(pc.fx * inv_z, 0.0, 0.0, pc.fy * inv_z, -pc.fx * tx * inv_z * inv_z,
                                 -pc.fy * ty * inv_z * inv_z);
  const mat2 cov2d = jacobian * cov_camera * transpose(jacobian) + mat2(SPLAT_DILATION, 0, 0, SPLAT_DILATION);
  const float a = cov2d[0][0], b = cov2d[0][1], c = cov2d[1][1];
  const float det = a * c - b * b;
  const float opacity = 1.0 / (1.0 + exp(-g.opacity_logit));
  if (!(det > 0.0) || !(opacity * 255.0 > 1.0)) {
    cull(i);
    return;
  }
  const float mid = 0.5 * (a + c);
  const float lambda_max = mid + sqrt(max(0.0, mid * mid - det));
  const float radius_f = ceil(sqrt(2.0 * log(255.0 * opacity)) * sqrt(lambda_max));
  const vec2 mean = vec2(pc.fx * p.x * inv_z + pc.cx, pc.fy * p.y * inv_z + pc.cy);
  // Tiles whose pixels lie within [mean - r, mean + r] (pixel i sits in tile i / TILE).
  const ivec2 tile_min = clamp(ivec2(floor((mean - radius_f) / float(TILE))), ivec2(0), ivec2(pc.tiles_x, pc.tiles_y));
  const ivec2 tile_max = clamp(ivec2(floor((mean + radius_f) / float(TILE))) + 1, ivec2(0), ivec2(pc.tiles_x, pc.tiles_y));
  if (tile_max.x <= tile_min.x || tile_max.y <= tile_min.y || !(radius_f < 1e6)) {
    cull(i);
    return;
  }
  // A Gaussian whose square is on screen stays visible (radius > 0: the densifier counts the
  // render) even where its ellipse reaches no tile; it then has no entries.
  const vec3 conic = vec3(c / det, -b / det, a / det);
  uint tiles = 0u;
  for (int ty = tile_min.y; ty < tile_max.y; ++ty)
    for (int tx = tile_min.x; tx < tile_max.x; ++tx) tiles += ellipse_reaches_tile(mean, conic, opacity, tx, ty) ? 1u : 0u;
  projected[i] = ProjectedGaussian(mean.x, mean.y, conic.x, conic.y, conic.z, p.z, opacity,
                                   max(0.0, 0.5 + float(SPLAT_SH_C0) * g.f_dc), uint(radius_f), tiles,
                                   uint[2](0u, 0u));
  depth_keys[i] = floatBitsToUint(p.z);
}
