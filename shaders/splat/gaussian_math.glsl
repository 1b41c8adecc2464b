#ifndef E2EGS_SHADERS_SPLAT_GAUSSIAN_MATH_GLSL
#define E2EGS_SHADERS_SPLAT_GAUSSIAN_MATH_GLSL
// Pieces of the projection that its forward and its VJP must compute identically.

#include "splat/splat_shared.h"
#include "splat/tile.glsl"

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

// Whether tile (tx, ty) holds a pixel centre where the Gaussian's alpha can reach 1/255, i.e. where
// q = d^T conic d <= 2 ln(255 opacity) (d = pixel - mean), the rasteriser's skip test written as a
// quadratic form. The minimum of q over the tile's rectangle of pixel centres is at the mean when
// it lies inside, else on an edge, where q is a 1-D quadratic minimised by clamping. Its square
// bounding box alone (the radius) lists an elongated footprint in tiles it never reaches; this
// leaves them out. The small relative margin keeps every tile the float rasteriser could use.
// project.comp counts with it and emit_intersections.comp emits with it, on the same float inputs:
// `precise` forbids the compiler to contract or reorder differently in the two, so both agree.
bool ellipse_reaches_tile(vec2 mean, vec3 conic, float opacity, int tx, int ty) {
  precise const float q_max = 2.0 * log(255.0 * opacity) * (1.0 + 1e-3) + 1e-3;
  precise const vec2 lo = vec2(tx, ty) * float(TILE) - mean;
  precise const vec2 hi = lo + float(TILE - 1u);
  if (lo.x <= 0.0 && hi.x >= 0.0 && lo.y <= 0.0 && hi.y >= 0.0) return true;
  const float a = conic.x, b = conic.y, c = conic.z;
  precise float q = 1e30;
  for (int k = 0; k < 2; ++k) {
    const float dx = k == 0 ? lo.x : hi.x;  // a vertical edge: dy minimises c dy^2 + 2 b dx dy
    precise const float dy = clamp(-b * dx / c, lo.y, hi.y);
    precise const float on_vertical = a * dx * dx + 2.0 * b * dx * dy + c * dy * dy;
    const float ey = k == 0 ? lo.y : hi.y;  // a horizontal edge
    precise const float ex = clamp(-b * ey / a, lo.x, hi.x);
    precise const float on_horizontal = a * ex * ex + 2.0 * b * ex * ey + c * ey * ey;
    q = min(q, min(on_vertical, on_horizontal));
  }
  return q <= q_max;
}

#endif
