#version 460
// Per-pixel positive/negative event counts of many windows at once (see accumulate_shared.h).
#extension GL_GOOGLE_include_directive : require

#include "events/accumulate_shared.h"
#include "common/compute.glsl"

layout(local_size_x = ACCUMULATE_WORKGROUP_SIZE) in;
layout(std430, binding = ACCUMULATE_BINDING_EVENTS) readonly buffer Events { uint events[]; };
layout(std430, binding = ACCUMULATE_BINDING_WINDOWS) readonly buffer Windows { EventWindow windows[]; };
layout(std430, binding = ACCUMULATE_BINDING_COUNTS) buffer Counts { uint counts[]; };
layout(push_constant) uniform Push { AccumulatePush pc; };

void main() {
  const uint group = linear_group_id();
  const uint window = group / pc.groups_per_window;
  if (window >= pc.window_count) return;
  const uint chunk = group - window * pc.groups_per_window;
  const EventWindow w = windows[window];
  const uint pixels = pc.width * pc.height;
  const uint total_groups = pc.groups_per_window * pc.window_count;
  const uint replica = (group * pc.replicas) / total_groups;  // groups * replicas << 2^32
  const uint positive_plane = ((replica * pc.window_count + window) * 2u) * pixels;

  const uint base = w.begin + chunk * ACCUMULATE_EVENTS_PER_GROUP;
  for (uint i = 0; i < ACCUMULATE_EVENTS_PER_THREAD; ++i) {
    const uint index = base + i * ACCUMULATE_WORKGROUP_SIZE + gl_LocalInvocationIndex;
    if (index >= w.end) break;
    const uint e = events[index];
    const uint x = e & EVENT_X_MASK;
    const uint y = (e >> EVENT_Y_SHIFT) & EVENT_Y_MASK;
    // Readers reject out-of-sensor events; the guard keeps a bad stream from writing elsewhere.
    if (x >= pc.width || y >= pc.height) continue;
    const uint plane = (e & EVENT_POLARITY_BIT) != 0u ? positive_plane : positive_plane + pixels;
    atomicAdd(counts[plane + y * pc.width + x], 1u);
  }
}
