#version 460
// ESIM-style events between two accepted samples of one pixel: log intensity is linear in time
// between them; every crossing of reference +- C emits an event at the interpolated time and
// moves the reference by C. Refractory period: crossings closer than it to the pixel's last
// event move the reference but emit nothing. Leak: the reference drifts down (towards ON events)
// at leak_rate thresholds per second. Shot noise: an event of random sign at a random time, with
// probability rate * dt per step, leaving the reference alone.
#extension GL_GOOGLE_include_directive : require

#include "sim/sim_shared.h"
#include "sim/sim_common.glsl"

layout(local_size_x = SIM_PIXEL_WORKGROUP_SIZE) in;
layout(std430, binding = SIM_EVENTS_BINDING_INTENSITY) readonly buffer Intensity { float intensity[]; };
layout(std430, binding = SIM_EVENTS_BINDING_LOG_PREVIOUS) buffer LogPrevious { float log_previous[]; };
layout(std430, binding = SIM_EVENTS_BINDING_STATE) buffer State { SimPixelState states[]; };
layout(std430, binding = SIM_EVENTS_BINDING_EVENTS) writeonly buffer Events { SimEvent events[]; };
layout(std430, binding = SIM_EVENTS_BINDING_COUNTER) buffer Counter { uint event_count; };
layout(push_constant) uniform Push { EventsPush pc; };

// A step is at most about one threshold, so a pixel crosses a handful of levels; the cap only
// guards against a pathological first sample.
const uint kMaxCrossingsPerStep = 64u;

void emit(uint pixel, bool positive, float fraction) {
  const uint slot = atomicAdd(event_count, 1u);
  if (slot < pc.capacity)  // the host checks the count for overflow
    events[slot] = SimEvent(pixel, (pc.step << 1) | (positive ? SIM_EVENT_POSITIVE : 0u), fraction);
}

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.pixels) return;
  SimPixelState s = states[i];
  const float l0 = log_previous[i];
  const float l1 = log_intensity(intensity[i], pc.log_mode, pc.log_eps);
  if (pc.initialize != 0u) {
    s.reference = l1;
    states[i] = s;
    log_previous[i] = l1;
    return;
  }
  s.reference -= pc.leak_rate * s.contrast_positive * pc.dt;

  for (uint n = 0; n < kMaxCrossingsPerStep; ++n) {
    const bool up = l1 - s.reference >= s.contrast_positive;
    const bool down = s.reference - l1 >= s.contrast_negative;
    if (!up && !down) break;
    const float target = up ? s.reference + s.contrast_positive : s.reference - s.contrast_negative;
    // Where the segment l0 -> l1 meets the level; 0 when the level was passed already at l0
    // (a leak drift or the first sample).
    const float fraction = l1 != l0 ? clamp((target - l0) / (l1 - l0), 0.0, 1.0) : 0.0;
    s.reference = target;
    const float t = pc.t_previous + fraction * pc.dt;
    if (t - s.last_event_time >= pc.refractory) {
      emit(i, up, fraction);
      s.last_event_time = t;
    }
  }

  if (pc.shot_noise_rate > 0.0) {
    const uint h = hash3(pc.seed, i, pc.global_step);
    if (to_unit(h) < pc.shot_noise_rate * pc.dt) emit(i, (hash_u32(h) & 1u) != 0u, to_unit(hash_u32(h ^ 0x68bc21ebu)));
  }
  states[i] = s;
  log_previous[i] = l1;
}
