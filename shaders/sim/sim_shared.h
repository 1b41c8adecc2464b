#ifndef E2EGS_SHADERS_SIM_SIM_SHARED_H
#define E2EGS_SHADERS_SIM_SIM_SHARED_H
// The event simulator's kernels: render_scene ray-casts a procedural room (intensity and depth),
// generate_events emits ESIM-style events between two consecutive samples, and
// reprojection_flow measures how far each pixel's surface point moves in the image over a probe
// interval (the host reduces it to the largest image speed and chooses the next time step so
// that nothing moves by more than render.max_pixel_motion between samples).
//
// Why image motion and not the change of log intensity: textures and silhouettes have hard
// edges, so a supersampled pixel's intensity jumps whenever an edge crosses one of its samples.
// No time step is short enough to split such a jump, and a max-|dL| rule collapses to its
// minimum step; bounding image motion bounds the timing error of every edge crossing instead.

#include "common/shared.h"

#define SIM_WORKGROUP_SIZE 64  // render: 8x8 pixel tiles
#define SIM_TILE 8
#define SIM_PIXEL_WORKGROUP_SIZE 256
#define SIM_MAX_PRIMITIVES 64  // staged in shared memory by every render workgroup

// Primitive kinds.
#define SIM_PRIMITIVE_ROOM 0u    // seen from inside: an axis-aligned box around the camera
#define SIM_PRIMITIVE_BOX 1u     // seen from outside, rotated by `yaw` about the world y axis
#define SIM_PRIMITIVE_SPHERE 2u
// Textures: albedo * (1 + contrast * pattern), pattern in [-1, 1] over face coordinates (u, v)
// in metres divided by texture_scale and rotated by texture_angle.
#define SIM_TEXTURE_CONSTANT 0u
#define SIM_TEXTURE_STEP 1u      // sign(u): a straight edge along v
#define SIM_TEXTURE_GRADIENT 2u  // clamp(u, -1, 1)
#define SIM_TEXTURE_CHECKER 3u
#define SIM_TEXTURE_STRIPES 4u
#define SIM_TEXTURE_NOISE 5u     // fractal value noise
#define SIM_TEXTURE_DOTS 6u
#define SIM_TEXTURE_GLYPHS 7u    // 3x5 bitmap characters chosen by hash

// Log transforms of intensity.
#define SIM_LOG_PLAIN 0u   // log(eps + I), I in [0, 1]
#define SIM_LOG_LINLOG 1u  // on x = 255 I: x ln(20) / 20 below 20, ln x above

// render_scene
#define SIM_RENDER_BINDING_PRIMITIVES 0
#define SIM_RENDER_BINDING_INTENSITY 1
#define SIM_RENDER_BINDING_DEPTH 2
// reprojection_flow
#define SIM_FLOW_BINDING_DEPTH 0
#define SIM_FLOW_BINDING_MOTION 1
// generate_events
#define SIM_EVENTS_BINDING_INTENSITY 0
#define SIM_EVENTS_BINDING_LOG_PREVIOUS 1
#define SIM_EVENTS_BINDING_STATE 2
#define SIM_EVENTS_BINDING_EVENTS 3
#define SIM_EVENTS_BINDING_COUNTER 4

#define SIM_EVENT_POSITIVE 1u

SHARED_BEGIN
// Angles arrive as cosine and sine: transcendental functions cost tens of instructions on CPU
// devices, and every ray would otherwise recompute them for every box.
struct SimPrimitive {
  uint kind;
  uint texture;
  uint seed;
  float radius;  // spheres
  float center_x, center_y, center_z;
  float texture_scale;
  float half_x, half_y, half_z;  // boxes and rooms
  float albedo;
  float contrast;
  float yaw_cos, yaw_sin;  // boxes: rotation about the world y axis
  float texture_cos;
  float texture_sin;  // rotation of the texture coordinates
  float reserved[3];
};

struct RenderPush {
  float rotation[9];  // camera-to-world, row-major
  float translation[3];
  float fx, fy, cx, cy;
  uint width, height;
  uint supersample;  // s x s rays per pixel
  // Primitives are grouped by kind (rooms, then boxes, then spheres), so that each ray runs
  // three uniform loops instead of branching on the kind of every primitive.
  uint room_count;
  uint box_count;
  uint sphere_count;
  float light_x, light_y, light_z;  // unit direction towards the light
  float ambient;                    // shade = ambient + (1 - ambient) |n . light|
};

struct FlowPush {
  float rotation[9];     // R of T_later_earlier (earlier camera frame to later), row-major
  float translation[3];  // t of T_later_earlier
  float fx, fy, cx, cy;
  uint width, height;
};

// Per-pixel sensor state between samples.
struct SimPixelState {
  float reference;  // log level of the last event (or of the start)
  float last_event_time;
  float contrast_positive;
  float contrast_negative;
};

// One emitted event; the host turns (step, fraction) into a time in double precision.
struct SimEvent {
  uint pixel;
  uint step_and_polarity;  // step << 1 | SIM_EVENT_POSITIVE
  float fraction;          // position in the step, [0, 1]
};

struct EventsPush {
  uint pixels;
  uint log_mode;
  float log_eps;
  uint step;  // index of this step within the current output block
  float t_previous;  // seconds (float: used only for the refractory period)
  float dt;
  float refractory;
  float shot_noise_rate;  // events per pixel per second
  float leak_rate;        // reference drift, thresholds per second
  uint seed;
  uint global_step;  // for the noise hash: unique over the whole run
  uint capacity;     // events the output buffer holds
  uint initialize;   // 1: take this sample as the start (reference = L), emit nothing
};
SHARED_END
SHARED_CHECK_SIZE(SimPrimitive, 80);
SHARED_CHECK_SIZE(RenderPush, 104);
SHARED_CHECK_OFFSET(RenderPush, fx, 48);
SHARED_CHECK_OFFSET(RenderPush, light_x, 88);
SHARED_CHECK_SIZE(FlowPush, 72);
SHARED_CHECK_OFFSET(FlowPush, fx, 48);
SHARED_CHECK_SIZE(SimPixelState, 16);
SHARED_CHECK_SIZE(SimEvent, 12);
SHARED_CHECK_SIZE(EventsPush, 52);

#endif
