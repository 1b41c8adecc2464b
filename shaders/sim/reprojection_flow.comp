#version 460
// Image displacement of each pixel's surface point between two camera poses: back-project with
// the rendered depth, move into the later camera, project, measure. Pixels that saw nothing give 0.
#extension GL_GOOGLE_include_directive : require

#include "sim/sim_shared.h"

layout(local_size_x = SIM_TILE, local_size_y = SIM_TILE) in;
layout(std430, binding = SIM_FLOW_BINDING_DEPTH) readonly buffer Depth { float depth[]; };
layout(std430, binding = SIM_FLOW_BINDING_MOTION) writeonly buffer Motion { float motion[]; };
layout(push_constant) uniform Push { FlowPush pc; };

void main() {
  const uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= pc.width || pixel.y >= pc.height) return;
  const uint index = pixel.y * pc.width + pixel.x;
  const float z = depth[index];
  if (!(z > 0.0)) {
    motion[index] = 0.0;
    return;
  }
  const vec2 p = vec2(pixel);  // OpenCV convention: integer coordinates are pixel centres
  const vec3 point = z * vec3((p.x - pc.cx) / pc.fx, (p.y - pc.cy) / pc.fy, 1.0);
  const mat3 rotation = transpose(mat3(pc.rotation[0], pc.rotation[1], pc.rotation[2], pc.rotation[3],
                                       pc.rotation[4], pc.rotation[5], pc.rotation[6], pc.rotation[7],
                                       pc.rotation[8]));
  const vec3 moved = rotation * point + vec3(pc.translation[0], pc.translation[1], pc.translation[2]);
  if (moved.z <= 1e-3) {  // passes behind the camera: as fast as it gets
    motion[index] = 1e6;
    return;
  }
  const vec2 q = vec2(pc.fx * moved.x / moved.z + pc.cx, pc.fy * moved.y / moved.z + pc.cy);
  motion[index] = length(q - p);
}
