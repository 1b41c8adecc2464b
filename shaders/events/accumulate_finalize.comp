#version 460
// E = C+ * n+ - C- * n- for every pixel of every window.
#extension GL_GOOGLE_include_directive : require

#include "events/accumulate_shared.h"
#include "common/compute.glsl"

layout(local_size_x = ACCUMULATE_FINALIZE_WORKGROUP_SIZE) in;
layout(std430, binding = FINALIZE_BINDING_COUNTS) readonly buffer Counts { uint counts[]; };
layout(std430, binding = FINALIZE_BINDING_MAPS) writeonly buffer Maps { float maps[]; };
layout(push_constant) uniform Push { FinalizePush pc; };

void main() {
  const uint index = linear_group_id() * ACCUMULATE_FINALIZE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.pixels * pc.window_count) return;
  const uint window = index / pc.pixels;
  const uint pixel = index - window * pc.pixels;
  const uint positive = counts[window * 2u * pc.pixels + pixel];
  const uint negative = counts[(window * 2u + 1u) * pc.pixels + pixel];
  maps[index] = pc.contrast_positive * float(positive) - pc.contrast_negative * float(negative);
}
