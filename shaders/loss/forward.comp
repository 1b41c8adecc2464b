#version 460
// One tile of the loss forward pass (loss_shared.h). E_hat is recomputed on the 5 px halo rather
// than read from a previous pass: two extra logs per halo pixel cost less than another pass over
// memory on bandwidth-bound devices. Pixels outside the image enter the blurs as zeros.
#extension GL_GOOGLE_include_directive : require

#include "loss/loss_shared.h"
#include "loss/loss_common.glsl"

#define R LOSS_SSIM_RADIUS
#define SPAN (LOSS_TILE + 2 * R)

layout(local_size_x = LOSS_TILE, local_size_y = LOSS_TILE) in;
layout(std430, binding = LOSS_FORWARD_BINDING_INTENSITY0) readonly buffer Intensity0 { float intensity0[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_INTENSITY1) readonly buffer Intensity1 { float intensity1[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_ALPHA0) readonly buffer Alpha0 { float alpha0[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_ALPHA1) readonly buffer Alpha1 { float alpha1[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_EVENTS) readonly buffer Events { float events[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_EDGES) readonly buffer Edges { float edges[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_PLANES) writeonly buffer Planes { float planes[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_PARTIALS) writeonly buffer Partials { LossPartial partials[]; };
layout(push_constant) uniform Push { LossForwardPush pc; };

shared float s_a[SPAN * SPAN];  // E
shared float s_b[SPAN * SPAN];  // E_hat
shared float s_rows[5][SPAN * LOSS_TILE];  // horizontal blurs of a, b, a^2, b^2, ab
shared float s_edge[LOSS_WORKGROUP_SIZE];
shared float s_dssim[LOSS_WORKGROUP_SIZE];
shared uint s_pixels[LOSS_WORKGROUP_SIZE];

float events_hat(uint p) {
  return log_intensity(intensity1[pc.intensity1 + p], pc.transform) -
         log_intensity(intensity0[pc.intensity0 + p], pc.transform);
}

bool counted(int x, int y, uint p) {
  const int b = int(pc.border);
  if (x < b || y < b || x >= int(pc.width) - b || y >= int(pc.height) - b) return false;
  if (pc.alpha_threshold > 0.0)
    return alpha0[pc.alpha0 + p] > pc.alpha_threshold && alpha1[pc.alpha1 + p] > pc.alpha_threshold;
  return true;
}

void main() {
  const uint lid = gl_LocalInvocationIndex;
  const ivec2 tile = ivec2(gl_WorkGroupID.xy) * LOSS_TILE;
  const ivec2 size = ivec2(pc.width, pc.height);

  for (uint i = lid; i < SPAN * SPAN; i += LOSS_WORKGROUP_SIZE) {
    const ivec2 q = tile - R + ivec2(i % SPAN, i / SPAN);
    float a = 0.0, b = 0.0;
    if (all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size))) {
      const uint p = uint(q.y) * pc.width + uint(q.x);
      a = events[pc.events + p];
      b = events_hat(p);
    }
    s_a[i] = a;
    s_b[i] = b;
  }
  barrier();

  for (uint i = lid; i < SPAN * LOSS_TILE; i += LOSS_WORKGROUP_SIZE) {
    const uint row = i / LOSS_TILE, column = i % LOSS_TILE;
    float ma = 0.0, mb = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0;
    for (uint k = 0; k < LOSS_SSIM_TAPS; ++k) {
      const float t = pc.transform.taps[k];
      const float a = s_a[row * SPAN + column + k], b = s_b[row * SPAN + column + k];
      ma += t * a;
      mb += t * b;
      saa += t * (a * a);
      sbb += t * (b * b);
      sab += t * (a * b);
    }
    s_rows[0][i] = ma;
    s_rows[1][i] = mb;
    s_rows[2][i] = saa;
    s_rows[3][i] = sbb;
    s_rows[4][i] = sab;
  }
  barrier();

  const uvec2 local = gl_LocalInvocationID.xy;
  const ivec2 q = tile + ivec2(local);
  float edge_term = 0.0, dssim_term = 0.0;
  uint pixel_term = 0;
  if (all(lessThan(q, size))) {
    float mu_a = 0.0, mu_b = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0;
    for (uint k = 0; k < LOSS_SSIM_TAPS; ++k) {
      const float t = pc.transform.taps[k];
      const uint j = (local.y + k) * LOSS_TILE + local.x;
      mu_a += t * s_rows[0][j];
      mu_b += t * s_rows[1][j];
      saa += t * s_rows[2][j];
      sbb += t * s_rows[3][j];
      sab += t * s_rows[4][j];
    }
    const uint centre = (local.y + R) * SPAN + local.x + R;
    const float a = s_a[centre], b = s_b[centre];
    const uint p = uint(q.y) * pc.width + uint(q.x);
    const bool keep = counted(q.x, q.y, p);
    const float m = keep ? 1.0 : 0.0;

    const float a1 = 2.0 * mu_a * mu_b + float(LOSS_SSIM_C1);
    const float a2 = 2.0 * (sab - mu_a * mu_b) + float(LOSS_SSIM_C2);
    const float b1 = mu_a * mu_a + mu_b * mu_b + float(LOSS_SSIM_C1);
    const float b2 = (saa - mu_a * mu_a) + (sbb - mu_b * mu_b) + float(LOSS_SSIM_C2);
    const float denominator = b1 * b2;
    const float ssim = (a1 * a2) / denominator;
    const float ds_dmu = (2.0 * mu_a * a2 - 2.0 * mu_a * a1) / denominator - ssim * (2.0 * mu_b / b1 - 2.0 * mu_b / b2);
    const float ds_dsbb = -ssim / b2;
    const float ds_dsab = 2.0 * a1 / denominator;

    // Selects, not products with m, keep a masked pixel's NaN out of the L2 term; the SSIM
    // partials are products, as in the oracle, so a NaN there reaches the neighbours' gradients.
    const float weight = pc.beta == 0.0 ? 1.0 : 1.0 + pc.beta * edges[pc.edges + p];
    const float diff = b - a;
    edge_term = keep ? weight * diff * diff : 0.0;
    dssim_term = keep ? 1.0 - ssim : 0.0;
    pixel_term = keep ? 1u : 0u;

    const uint n = pc.width * pc.height;
    planes[LOSS_PLANE_EVENTS_HAT * n + p] = b;
    planes[LOSS_PLANE_MASK * n + p] = m;
    planes[LOSS_PLANE_D_EDGE * n + p] = keep ? 2.0 * weight * diff : 0.0;
    planes[LOSS_PLANE_D_MU * n + p] = -m * ds_dmu;
    planes[LOSS_PLANE_D_SBB * n + p] = -m * ds_dsbb;
    planes[LOSS_PLANE_D_SAB * n + p] = -m * ds_dsab;
  }

  s_edge[lid] = edge_term;
  s_dssim[lid] = dssim_term;
  s_pixels[lid] = pixel_term;
  barrier();
  for (uint stride = LOSS_WORKGROUP_SIZE / 2; stride > 0; stride /= 2) {
    if (lid < stride) {
      s_edge[lid] += s_edge[lid + stride];
      s_dssim[lid] += s_dssim[lid + stride];
      s_pixels[lid] += s_pixels[lid + stride];
    }
    barrier();
  }
  if (lid == 0)
    partials[gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x] = LossPartial(s_edge[0], s_dssim[0], s_pixels[0], 0u);
}
