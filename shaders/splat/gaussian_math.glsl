#ifndef E2EGS_SHADERS_SPLAT_GAUSSIAN_MATH_GLSL
#define E2EGS_SHADERS_SPLAT_GAUSSIAN_MATH_GLSL
// Pieces of the projection that its forward and its VJP must compute identically.

#include "splat/splat_shared.h"

mat3 rotation_from_quaternion(vec4 q) {  // q = (w, x, y, z), normalised
  const float w = q.x, x = q.y, y = q.z, z = q.w;
  return transpose(mat3(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)));
}

mat3 camera_rotation(SplatCameraPush cam) {  // R_cw from its row-major push constant
  return transpose(mat3(cam.rotation[0], cam.rotation[1], cam.rotation[2], cam.rotation[3], cam.rotation[4],
                        cam.rotation[5], cam.rotation[6], cam.rotation[7], cam.rotation[8]));
}

vec3 camera_translation(SplatCameraPush cam) { return vec3(cam.translation[0], cam.translation[1], cam.translation[2]); }

// Tangent limits (x/z, y/z) beyond which the EWA Jacobian is evaluated at the clamped direction.
vec2 tangent_limits(SplatCameraPush cam) {
  return vec2(SPLAT_TANGENT_CLAMP * max(cam.cx + 0.5, float(cam.width) - 0.5 - cam.cx) / cam.fx,
              SPLAT_TANGENT_CLAMP * max(cam.cy + 0.5, float(cam.height) - 0.5 - cam.cy) / cam.fy);
}

#endif
