#version 460
// Analytic ray casting of the simulator's procedural scene: per pixel, s x s supersampled rays
// (box filter) for intensity, and the z-depth of the pixel-centre ray.
#extension GL_GOOGLE_include_directive : require

#include "sim/sim_shared.h"
#include "sim/sim_common.glsl"
#include "sim/textures.glsl"

layout(local_size_x = SIM_TILE, local_size_y = SIM_TILE) in;
layout(std430, binding = SIM_RENDER_BINDING_PRIMITIVES) readonly buffer Primitives { SimPrimitive primitives[]; };
layout(std430, binding = SIM_RENDER_BINDING_INTENSITY) writeonly buffer Intensity { float intensity[]; };
layout(std430, binding = SIM_RENDER_BINDING_DEPTH) writeonly buffer Depth { float depth[]; };
layout(push_constant) uniform Push { RenderPush pc; };

const float kNoHit = 1e30;

// Every ray tests every primitive: read them from shared memory, not the storage buffer.
shared SimPrimitive s_primitives[SIM_MAX_PRIMITIVES];

struct Hit {
  float t;
  vec3 normal;  // unit, facing the ray
  vec2 uv;      // face coordinates in metres
  uint primitive;
};

vec3 centre_of(SimPrimitive p) { return vec3(p.center_x, p.center_y, p.center_z); }
vec3 half_of(SimPrimitive p) { return vec3(p.half_x, p.half_y, p.half_z); }

// Face coordinates of a point on the face of an axis-aligned box with normal along `axis`.
vec2 face_uv(vec3 local, uint axis) {
  return axis == 0u ? local.zy : (axis == 1u ? local.xz : local.xy);
}

// Rotation about y by the angle with cosine c and sine s.
vec3 rotate_y(vec3 v, float c, float s) { return vec3(c * v.x + s * v.z, v.y, -s * v.x + c * v.z); }

void intersect_room(SimPrimitive p, vec3 o, vec3 d, uint index, inout Hit hit) {
  const vec3 local = o - centre_of(p);
  const vec3 h = half_of(p);
  const vec3 inv = 1.0 / d;
  const vec3 t_far = max((h - local) * inv, (-h - local) * inv);  // exit distance per axis
  float t = t_far.x;
  uint axis = 0u;
  if (t_far.y < t) { t = t_far.y; axis = 1u; }
  if (t_far.z < t) { t = t_far.z; axis = 2u; }
  if (t <= 1e-4 || t >= hit.t) return;
  const vec3 point = local + t * d;
  vec3 n = vec3(0.0);
  n[axis] = -sign(d[axis]);
  hit = Hit(t, n, face_uv(point, axis), index);
}

void intersect_box(SimPrimitive p, vec3 o, vec3 d, uint index, inout Hit hit) {
  const vec3 local_o = rotate_y(o - centre_of(p), p.yaw_cos, -p.yaw_sin);
  const vec3 local_d = rotate_y(d, p.yaw_cos, -p.yaw_sin);
  const vec3 h = half_of(p);
  const vec3 inv = 1.0 / local_d;
  const vec3 t0 = (-h - local_o) * inv, t1 = (h - local_o) * inv;
  const vec3 t_near = min(t0, t1), t_far = max(t0, t1);
  float t = t_near.x;
  uint axis = 0u;
  if (t_near.y > t) { t = t_near.y; axis = 1u; }
  if (t_near.z > t) { t = t_near.z; axis = 2u; }
  const float exit = min(min(t_far.x, t_far.y), t_far.z);
  if (t > exit || t <= 1e-4 || t >= hit.t) return;
  const vec3 point = local_o + t * local_d;
  vec3 n = vec3(0.0);
  n[axis] = -sign(local_d[axis]);
  hit = Hit(t, rotate_y(n, p.yaw_cos, p.yaw_sin), face_uv(point, axis), index);
}

void intersect_sphere(SimPrimitive p, vec3 o, vec3 d, uint index, inout Hit hit) {
  const vec3 oc = o - centre_of(p);
  const float a = dot(d, d), b = dot(oc, d), c = dot(oc, oc) - p.radius * p.radius;
  const float disc = b * b - a * c;
  if (disc < 0.0) return;
  const float t = (-b - sqrt(disc)) / a;
  if (t <= 1e-4 || t >= hit.t) return;
  const vec3 n = normalize(oc + t * d);
  // Longitude and latitude in metres along the surface.
  const vec2 uv = vec2(atan(n.z, n.x), asin(clamp(n.y, -1.0, 1.0))) * p.radius;
  hit = Hit(t, n, uv, index);
}

float shade(vec3 o, vec3 d, out float t_hit) {
  Hit hit = Hit(kNoHit, vec3(0.0), vec2(0.0), 0u);
  uint i = 0;
  for (uint end = pc.room_count; i < end; ++i) intersect_room(s_primitives[i], o, d, i, hit);
  for (uint end = i + pc.box_count; i < end; ++i) intersect_box(s_primitives[i], o, d, i, hit);
  for (uint end = i + pc.sphere_count; i < end; ++i) intersect_sphere(s_primitives[i], o, d, i, hit);
  t_hit = hit.t;
  if (hit.t >= kNoHit) return 0.0;
  const SimPrimitive p = s_primitives[hit.primitive];
  const vec2 uv = mat2(p.texture_cos, p.texture_sin, -p.texture_sin, p.texture_cos) * hit.uv / p.texture_scale;
  const float albedo = p.albedo * (1.0 + p.contrast * texture_pattern(p.texture, uv, p.seed));
  const vec3 light = vec3(pc.light_x, pc.light_y, pc.light_z);
  const float lighting = pc.ambient + (1.0 - pc.ambient) * abs(dot(hit.normal, light));
  return clamp(albedo * lighting, 0.0, 1.0);
}

void main() {
  const uint count = min(pc.room_count + pc.box_count + pc.sphere_count, SIM_MAX_PRIMITIVES);
  for (uint i = gl_LocalInvocationIndex; i < count; i += SIM_TILE * SIM_TILE) s_primitives[i] = primitives[i];
  barrier();
  const uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= pc.width || pixel.y >= pc.height) return;
  const mat3 rotation = transpose(mat3(pc.rotation[0], pc.rotation[1], pc.rotation[2], pc.rotation[3],
                                       pc.rotation[4], pc.rotation[5], pc.rotation[6], pc.rotation[7],
                                       pc.rotation[8]));  // GLSL matrices are column-major
  const vec3 origin = vec3(pc.translation[0], pc.translation[1], pc.translation[2]);
  const uint s = max(pc.supersample, 1u);
  float sum = 0.0;
  float t_centre = kNoHit;
  for (uint sy = 0; sy < s; ++sy)
    for (uint sx = 0; sx < s; ++sx) {
      // OpenCV pixel coordinates, as calibrations use them: integer coordinates are pixel centres.
      const vec2 p = vec2(pixel) + (vec2(sx, sy) + 0.5) / float(s) - 0.5;
      const vec3 ray_camera = vec3((p.x - pc.cx) / pc.fx, (p.y - pc.cy) / pc.fy, 1.0);
      float t;
      sum += shade(origin, rotation * ray_camera, t);
      if (sx == s / 2u && sy == s / 2u) t_centre = t;  // the centre ray when s is odd
    }
  if (s % 2u == 0u) {
    const vec2 centre = vec2(pixel);
    shade(origin, rotation * vec3((centre.x - pc.cx) / pc.fx, (centre.y - pc.cy) / pc.fy, 1.0), t_centre);
  }
  const uint index = pixel.y * pc.width + pixel.x;
  intensity[index] = sum / float(s * s);
  // The camera ray has z = 1 in camera coordinates, so the hit distance along it is the z-depth.
  depth[index] = t_centre >= kNoHit ? 0.0 : t_centre;
}
