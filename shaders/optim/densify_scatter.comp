#version 460
// Densify, pass 3: write each source's outputs at its scanned offset in the other (ping-pong)
// buffers, so the output keeps source index order with a clone or the two children in its
// source's place. Survivors keep their moments; clones and children start from zero moments.
// A child (3DGS's split, N = 2): mean + R(q/|q|) (exp(log_scale) * z) with z ~ N(0, I) drawn from
// the counter-based hash keyed by (seed, step, source index), log_scale - log(1.6), rotation,
// opacity and colour copied.
#extension GL_GOOGLE_include_directive : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_SCATTER_BINDING_DECISIONS) readonly buffer Decisions { uint decisions[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_PARAMS) readonly buffer Params { GaussianParams params[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_FIRST_MOMENTS) readonly buffer FirstMoments { GaussianParams first_moments[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_SECOND_MOMENTS) readonly buffer SecondMoments { GaussianParams second_moments[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_OUT_PARAMS) writeonly buffer OutParams { GaussianParams out_params[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_OUT_FIRST_MOMENTS) writeonly buffer OutFirstMoments { GaussianParams out_first_moments[]; };
layout(std430, binding = OPTIM_SCATTER_BINDING_OUT_SECOND_MOMENTS) writeonly buffer OutSecondMoments { GaussianParams out_second_moments[]; };
layout(push_constant) uniform Push { DensifyPush pc; };

const float PI = 3.14159265358979323846;
const GaussianParams ZERO = GaussianParams(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);

mat3 rotation_from_quaternion(vec4 q) {  // q = (w, x, y, z), normalised
  const float w = q.x, x = q.y, y = q.z, z = q.w;
  return transpose(mat3(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)));
}

// The angle lies in (-pi, pi], where Vulkan bounds the error of sin and cos.
vec2 box_muller(uint key, uint draw) {
  const float radius = sqrt(-2.0 * log(optim_uniform(optim_random_bits(key, draw))));
  const float angle = 2.0 * PI * optim_uniform(optim_random_bits(key, draw + 1u)) - PI;
  return radius * vec2(cos(angle), sin(angle));
}

GaussianParams split_child(GaussianParams g, uint key, uint child) {
  const uint first_draw = child * OPTIM_NORMALS_PER_CHILD;
  const vec3 z = vec3(box_muller(key, first_draw), box_muller(key, first_draw + 2u).x);
  const vec4 q = vec4(g.rot_w, g.rot_x, g.rot_y, g.rot_z);
  const float q_norm = length(q);
  // A zero quaternion renders as culled; sampling axis-aligned keeps its children finite.
  const mat3 rotation = q_norm > 0.0 ? rotation_from_quaternion(q / q_norm) : mat3(1.0);
  const vec3 offset = rotation * (exp(vec3(g.log_scale_x, g.log_scale_y, g.log_scale_z)) * z);
  GaussianParams c = g;
  c.mean_x += offset.x;
  c.mean_y += offset.y;
  c.mean_z += offset.z;
  c.log_scale_x -= pc.split_log_scale_shrink;
  c.log_scale_y -= pc.split_log_scale_shrink;
  c.log_scale_z -= pc.split_log_scale_shrink;
  return c;
}

void main() {
  const uint i = optim_gaussian_index();
  if (i >= pc.count) return;
  const uint decision = decisions[i];
  if (decision == OPTIM_DECISION_PRUNE) return;
  const uint o = offsets[i];
  const GaussianParams g = params[i];
  if (decision == OPTIM_DECISION_SPLIT) {
    const uint key = optim_random_key(pc.seed_lo, pc.seed_hi, pc.step, i);
    for (uint child = 0u; child < OPTIM_SPLIT_CHILDREN; ++child) {
      out_params[o + child] = split_child(g, key, child);
      out_first_moments[o + child] = ZERO;
      out_second_moments[o + child] = ZERO;
    }
    return;
  }
  out_params[o] = g;
  out_first_moments[o] = first_moments[i];
  out_second_moments[o] = second_moments[i];
  if (decision == OPTIM_DECISION_CLONE) {
    out_params[o + 1u] = g;
    out_first_moments[o + 1u] = ZERO;
    out_second_moments[o + 1u] = ZERO;
  }
}
