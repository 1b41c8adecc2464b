#version 460
// After one render's backward: per Gaussian visible in it (radius > 0), add the norm of its
// scaled screen-space mean gradient, count the render, and keep the largest radius. A non-finite
// gradient leaves that Gaussian's statistics as they were: the average it feeds would otherwise
// stay NaN until the next reset.
#extension GL_GOOGLE_include_directive : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_STATS_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = OPTIM_STATS_BINDING_MEAN2D_GRADIENT) readonly buffer Mean2dGradient { vec2 mean2d_gradient[]; };
layout(std430, binding = OPTIM_STATS_BINDING_STATS) buffer Stats { GaussianStats stats[]; };
layout(push_constant) uniform Push { DensityStatsPush pc; };

void main() {
  const uint i = optim_gaussian_index();
  if (i >= pc.count) return;
  const uint radius = projected[i].radius;
  if (radius == 0u) return;
  const vec2 g = mean2d_gradient[i] * vec2(pc.gradient_scale_x, pc.gradient_scale_y);
  if (any(isnan(g)) || any(isinf(g))) return;
  GaussianStats s = stats[i];
  s.gradient_norm_sum += length(g);
  s.visible_count += 1u;
  s.max_radius = max(s.max_radius, radius);
  stats[i] = s;
}
