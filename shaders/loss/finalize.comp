#version 460
// Sums the forward pass's tile partials into one LossResult (loss_shared.h). Each thread walks a
// fixed stride of tiles and a fixed tree combines the threads, so the same inputs give the same
// bits on every run; the pixel count is an exact integer sum.
#extension GL_GOOGLE_include_directive : require

#include "loss/loss_shared.h"

layout(local_size_x = LOSS_FINALIZE_WORKGROUP_SIZE) in;
layout(std430, binding = LOSS_FINALIZE_BINDING_TERMS) readonly buffer Terms { vec4 terms[]; };
layout(std430, binding = LOSS_FINALIZE_BINDING_RESULTS) writeonly buffer Results { LossResult results[]; };
layout(push_constant) uniform Push { LossFinalizePush pc; };

shared float s_edge[LOSS_FINALIZE_WORKGROUP_SIZE];
shared float s_dssim[LOSS_FINALIZE_WORKGROUP_SIZE];
shared uint s_pixels[LOSS_FINALIZE_WORKGROUP_SIZE];

void main() {
  const uint lid = gl_LocalInvocationIndex;
  float edge = 0.0, dssim = 0.0;
  uint pixels = 0;
  for (uint i = lid; i < pc.tiles; i += LOSS_FINALIZE_WORKGROUP_SIZE) {
    const vec4 partial = terms[pc.pixels + i];
    edge += partial.x;
    dssim += partial.y;
    pixels += uint(partial.z);
  }
  s_edge[lid] = edge;
  s_dssim[lid] = dssim;
  s_pixels[lid] = pixels;
  barrier();
  for (uint stride = LOSS_FINALIZE_WORKGROUP_SIZE / 2; stride > 0; stride /= 2) {
    if (lid < stride) {
      s_edge[lid] += s_edge[lid + stride];
      s_dssim[lid] += s_dssim[lid + stride];
      s_pixels[lid] += s_pixels[lid + stride];
    }
    barrier();
  }
  if (lid != 0) return;
  const uint n = s_pixels[0];
  if (n == 0) {
    results[pc.slot] = LossResult(0.0, 0.0, 0.0, 0u);
    return;
  }
  const float l_edge = s_edge[0] / float(n);
  const float l_dssim = s_dssim[0] / float(n);
  results[pc.slot] = LossResult((1.0 - pc.lambda) * l_edge + pc.lambda * l_dssim, l_edge, l_dssim, n);
}
