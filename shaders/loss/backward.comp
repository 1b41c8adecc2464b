#version 460
// One tile of the loss backward pass (loss_shared.h):
//   dL/dE_hat = ((1 - lambda) t.x + c (G*t.y + 2 E_hat G*t.z + E G*t.w)) / |Omega|, t the terms and
//   c = LossBackwardPush::blurred_scale (lambda, or 1 at lambda = 0),
//   dL/dI1 = weight dL/dE_hat L'(I1),  dL/dI0 = -weight dL/dE_hat L'(I0).
// |Omega| comes from the result slot the finalize pass wrote, so no host round trip sits between
// forward and backward; |Omega| = 0 writes zeros.
#extension GL_GOOGLE_include_directive : require

#include "loss/loss_shared.h"
#include "loss/loss_common.glsl"

#define R LOSS_SSIM_RADIUS
#define SPAN (LOSS_TILE + 2 * R)
#define WINDOW (LOSS_BLOCK + 2 * R)
#define STRIPS (LOSS_TILE / LOSS_BLOCK)

layout(local_size_x = LOSS_WORKGROUP_SIZE) in;
layout(std430, binding = LOSS_BACKWARD_BINDING_TERMS) readonly buffer Terms { vec4 terms[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_PIXELS) readonly buffer Pixels { vec2 pixels[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_EVENTS) readonly buffer Events { float events[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_INTENSITY0) readonly buffer Intensity0 { float intensity0[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_INTENSITY1) readonly buffer Intensity1 { float intensity1[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_RESULTS) readonly buffer Results { LossResult results[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_GRAD0) writeonly buffer Grad0 { float grad0[]; };
layout(std430, binding = LOSS_BACKWARD_BINDING_GRAD1) writeonly buffer Grad1 { float grad1[]; };
layout(push_constant) uniform Push { LossBackwardPush pc; };

// Packed and blocked as in forward.comp.
shared vec4 s_in[SPAN * SPAN];            // the terms (loss_shared.h), zero outside the image
shared vec2 s_rows[SPAN * LOSS_TILE];     // horizontal blurs of t.y, t.z (no vec3: its stride may be 16)
shared float s_rows_w[SPAN * LOSS_TILE];  // and of t.w
#if SPAN * SPAN * 16 + SPAN * LOSS_TILE * 12 > LOSS_MAX_SHARED_BYTES
#error "backward tiles exceed the shared memory every Vulkan device has"
#endif

void write_gradients(ivec2 q, vec3 blurred, float edge_term, float inv_pixels) {
  const uint p = uint(q.y) * pc.width + uint(q.x);
  const float d_edge = edge_term * inv_pixels;
  const float d_blurred = (blurred.x + 2.0 * pixels[p].x * blurred.y + events[pc.events + p] * blurred.z) * inv_pixels;
  const float d_events_hat = pc.weight * ((1.0 - pc.lambda) * d_edge + pc.blurred_scale * d_blurred);
  grad1[pc.grad1 + p] = d_events_hat * log_intensity_derivative(intensity1[pc.intensity1 + p], pc.transform);
  grad0[pc.grad0 + p] = -d_events_hat * log_intensity_derivative(intensity0[pc.intensity0 + p], pc.transform);
}

void main() {
  const uint lid = gl_LocalInvocationIndex;
  const ivec2 tile = ivec2(gl_WorkGroupID.xy) * LOSS_TILE;
  const ivec2 size = ivec2(pc.width, pc.height);
  const uint omega = results[pc.slot].pixels;

  // Uniform per dispatch, so the barriers below stay in uniform control flow.
  if (omega == 0) {
    for (uint i = lid; i < LOSS_TILE * LOSS_TILE; i += LOSS_WORKGROUP_SIZE) {
      const ivec2 q = tile + ivec2(i % LOSS_TILE, i / LOSS_TILE);
      if (all(lessThan(q, size))) {
        const uint p = uint(q.y) * pc.width + uint(q.x);
        grad0[pc.grad0 + p] = 0.0;
        grad1[pc.grad1 + p] = 0.0;
      }
    }
    return;
  }

  for (uint i = lid; i < SPAN * SPAN; i += LOSS_WORKGROUP_SIZE) {
    const ivec2 q = tile - R + ivec2(i % SPAN, i / SPAN);
    vec4 v = vec4(0.0);
    if (all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size))) v = terms[uint(q.y) * pc.width + uint(q.x)];
    s_in[i] = v;
  }
  barrier();

  if (lid < SPAN * STRIPS) {
    const uint row = lid / STRIPS, column = (lid % STRIPS) * LOSS_BLOCK;
    vec3 sums[LOSS_BLOCK];
    for (uint o = 0; o < LOSS_BLOCK; ++o) sums[o] = vec3(0.0);
    for (uint j = 0; j < WINDOW; ++j) {
      const vec3 v = s_in[row * SPAN + column + j].yzw;
      for (uint o = 0; o < LOSS_BLOCK; ++o) {
        const uint k = j - o;  // wraps for j < o, which k < TAPS rejects
        if (k < LOSS_SSIM_TAPS) sums[o] += pc.transform.taps[k] * v;
      }
    }
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      s_rows[row * LOSS_TILE + column + o] = sums[o].xy;
      s_rows_w[row * LOSS_TILE + column + o] = sums[o].z;
    }
  }
  barrier();

  if (lid >= LOSS_TILE * STRIPS) return;
  const uint column = lid % LOSS_TILE, row = (lid / LOSS_TILE) * LOSS_BLOCK;
  vec3 sums[LOSS_BLOCK];
  for (uint o = 0; o < LOSS_BLOCK; ++o) sums[o] = vec3(0.0);
  for (uint j = 0; j < WINDOW; ++j) {
    const uint at = (row + j) * LOSS_TILE + column;
    const vec3 v = vec3(s_rows[at], s_rows_w[at]);
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      const uint k = j - o;
      if (k < LOSS_SSIM_TAPS) sums[o] += pc.transform.taps[k] * v;
    }
  }
  const float inv_pixels = 1.0 / float(omega);
  for (uint o = 0; o < LOSS_BLOCK; ++o) {
    const ivec2 q = tile + ivec2(column, row + o);
    if (all(lessThan(q, size))) write_gradients(q, sums[o], s_in[(row + o + R) * SPAN + column + R].x, inv_pixels);
  }
}
