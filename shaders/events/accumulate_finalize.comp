#version 460
// Folds the count replicas into replica 0, then E = C+ * n+ - C- * n- for every pixel of every
// window.
#extension GL_GOOGLE_include_directive : require

#include "events/accumulate_shared.h"
#include "common/compute.glsl"

layout(local_size_x = ACCUMULATE_FINALIZE_WORKGROUP_SIZE) in;
layout(std430, binding = FINALIZE_BINDING_COUNTS) buffer Counts { uint counts[]; };
layout(std430, binding = FINALIZE_BINDING_MAPS) writeonly buffer Maps { float maps[]; };
layout(push_constant) uniform Push { FinalizePush pc; };

void main() {
  const uint index = linear_group_id() * ACCUMULATE_FINALIZE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (index >= pc.pixels * pc.window_count) return;
  const uint window = index / pc.pixels;
  const uint pixel = index - window * pc.pixels;
  const uint positive_index = window * 2u * pc.pixels + pixel;
  const uint negative_index = positive_index + pc.pixels;
  const uint replica_stride = pc.window_count * 2u * pc.pixels;
  uint positive = counts[positive_index];
  uint negative = counts[negative_index];
  for (uint r = 1; r < pc.replicas; ++r) {
    positive += counts[r * replica_stride + positive_index];
    negative += counts[r * replica_stride + negative_index];
  }
  if (pc.replicas > 1) {
    counts[positive_index] = positive;
    counts[negative_index] = negative;
  }
  maps[index] = pc.contrast_positive * float(positive) - pc.contrast_negative * float(negative);
}
