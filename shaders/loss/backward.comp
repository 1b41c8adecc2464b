#version 460
// One tile of the loss backward pass (loss_shared.h):
//   dL/dE_hat = ((1 - lambda) D_EDGE + lambda (G*D_MU + 2 E_hat G*D_SBB + E G*D_SAB)) / |Omega|,
//   dL/dI1 = weight dL/dE_hat L'(I1),  dL/dI0 = -weight dL/dE_hat L'(I0).
// |Omega| comes from the result slot the finalize pass wrote, so no host round trip sits between
// forward and backward; |Omega| = 0 writes zeros.
#extension GL_GOOGLE_include_directive : require

#include "loss/loss_shared.h"
#include "loss/loss_common.glsl"

#define R LOSS_SSIM_RADIUS
#define SPAN (LOSS_TILE + 2 * R)

layout(local_size_x = LOSS_TILE, local_size_y = LOSS_TILE) in;
layout(std430, binding = LOSS_BACKWARD_BINDING_PLANES) readonly buffer Planes { float planes[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_EVENTS) readonly buffer Events { float events[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_INTENSITY0) readonly buffer Intensity0 { float intensity0[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_INTENSITY1) readonly buffer Intensity1 { float intensity1[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_RESULTS) readonly buffer Results { LossResult results[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_GRAD0) writeonly buffer Grad0 { float grad0[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_GRAD1) writeonly buffer Grad1 { float grad1[]; };
layout(push_constant) uniform Push { LossBackwardPush pc; };

shared float s_in[3][SPAN * SPAN];          // D_MU, D_SBB, D_SAB with halo
shared float s_rows[3][SPAN * LOSS_TILE];   // their horizontal blurs

void main() {
  const uint lid = gl_LocalInvocationIndex;
  const ivec2 tile = ivec2(gl_WorkGroupID.xy) * LOSS_TILE;
  const ivec2 size = ivec2(pc.width, pc.height);
  const uint n = pc.width * pc.height;
  const uint pixels = results[pc.slot].pixels;

  // Uniform per dispatch, so the barriers below stay in uniform control flow.
  if (pixels == 0) {
    const ivec2 q = tile + ivec2(gl_LocalInvocationID.xy);
    if (all(lessThan(q, size))) {
      const uint p = uint(q.y) * pc.width + uint(q.x);
      grad0[pc.grad0 + p] = 0.0;
      grad1[pc.grad1 + p] = 0.0;
    }
    return;
  }

  for (uint i = lid; i < SPAN * SPAN; i += LOSS_WORKGROUP_SIZE) {
    const ivec2 q = tile - R + ivec2(i % SPAN, i / SPAN);
    const bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
    const uint p = inside ? uint(q.y) * pc.width + uint(q.x) : 0u;
    s_in[0][i] = inside ? planes[LOSS_PLANE_D_MU * n + p] : 0.0;
    s_in[1][i] = inside ? planes[LOSS_PLANE_D_SBB * n + p] : 0.0;
    s_in[2][i] = inside ? planes[LOSS_PLANE_D_SAB * n + p] : 0.0;
  }
  barrier();

  for (uint i = lid; i < SPAN * LOSS_TILE; i += LOSS_WORKGROUP_SIZE) {
    const uint row = i / LOSS_TILE, column = i % LOSS_TILE;
    float s0 = 0.0, s1 = 0.0, s2 = 0.0;
    for (uint k = 0; k < LOSS_SSIM_TAPS; ++k) {
      const float t = pc.transform.taps[k];
      const uint j = row * SPAN + column + k;
      s0 += t * s_in[0][j];
      s1 += t * s_in[1][j];
      s2 += t * s_in[2][j];
    }
    s_rows[0][i] = s0;
    s_rows[1][i] = s1;
    s_rows[2][i] = s2;
  }
  barrier();

  const uvec2 local = gl_LocalInvocationID.xy;
  const ivec2 q = tile + ivec2(local);
  if (!all(lessThan(q, size))) return;
  float g_mu = 0.0, g_sbb = 0.0, g_sab = 0.0;
  for (uint k = 0; k < LOSS_SSIM_TAPS; ++k) {
    const float t = pc.transform.taps[k];
    const uint j = (local.y + k) * LOSS_TILE + local.x;
    g_mu += t * s_rows[0][j];
    g_sbb += t * s_rows[1][j];
    g_sab += t * s_rows[2][j];
  }
  const uint p = uint(q.y) * pc.width + uint(q.x);
  const float inv_pixels = 1.0 / float(pixels);
  const float d_edge = planes[LOSS_PLANE_D_EDGE * n + p] * inv_pixels;
  const float d_dssim = (g_mu + 2.0 * planes[LOSS_PLANE_EVENTS_HAT * n + p] * g_sbb + events[pc.events + p] * g_sab) * inv_pixels;
  const float d_events_hat = pc.weight * ((1.0 - pc.lambda) * d_edge + pc.lambda * d_dssim);
  grad1[pc.grad1 + p] = d_events_hat * log_intensity_derivative(intensity1[pc.intensity1 + p], pc.transform);
  grad0[pc.grad0 + p] = -d_events_hat * log_intensity_derivative(intensity0[pc.intensity0 + p], pc.transform);
}
