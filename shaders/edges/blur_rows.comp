#version 460
// Horizontal pass of the separable Gaussian (see edge_shared.h): taps beyond the row read zero.
#extension GL_GOOGLE_include_directive : require

#include "edges/edge_shared.h"
#include "common/compute.glsl"

layout(local_size_x = EDGE_WORKGROUP_SIZE) in;
layout(std430, binding = EDGE_BLUR_BINDING_INPUT) readonly buffer Input { float src[]; };
layout(std430, binding = EDGE_BLUR_BINDING_TAPS) readonly buffer Taps { float taps[]; };
layout(std430, binding = EDGE_BLUR_BINDING_OUTPUT) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { EdgeBlurPush pc; };

void main() {
  const uint index = linear_group_id() * EDGE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.width * pc.height * pc.planes) return;
  const int x = int(index % pc.width);
  const int r = int(pc.radius);
  const int lo = max(-r, -x);
  const int hi = min(r, int(pc.width) - 1 - x);
  float s = 0.0;
  for (int i = lo; i <= hi; ++i) s += taps[pc.tap_offset + uint(i + r)] * src[uint(int(index) + i)];
  dst[index] = s;
}
