#version 460
// VJP of project.comp, one Gaussian per invocation: the Gaussian's 2D gradients (summed over its
// tile entries) -> gradients of its pre-activation parameters, ADDED to the gradient buffer so that
// several renders accumulate; its screen-space mean gradient; and its share of the pose gradient
// (left perturbation: dp_c/drho = I, dp_c/dtheta = -[p_c]x, dSigma_c/dtheta = [theta]x Sigma_c -
// Sigma_c [theta]x), written for pose_reduce.
//
// Chain, as in the CPU oracle: conic = Sigma2D^-1 gives dL/dSigma2D = -C G C (G the symmetric
// gradient of (a, b, c)); Sigma2D = J Sigma_c J^T + 0.3 I; J depends on (tx, ty, z) with the
// tangent clamp (clamped: tx = +-lim z, so dtx/dx = 0 and dtx/dz = tx / z); Sigma_c = W Sigma W^T,
// Sigma = M M^T, M = R(q / |q|) diag(exp s); p_c = W mu + t; mean2D = (fx x / z + cx, fy y / z + cy).
#extension GL_GOOGLE_include_directive : require

#include "splat/splat_backward_shared.h"
#include "common/compute.glsl"
#include "splat/gaussian_math.glsl"

layout(local_size_x = SPLAT_WORKGROUP_SIZE) in;
layout(constant_id = 0) const uint ACCUMULATION = SPLAT_ACCUMULATE_ENTRY_SLOTS;

layout(std430, binding = SPLAT_PBWD_BINDING_GAUSSIANS) readonly buffer Gaussians { GaussianParams gaussians[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_ENTRY_BEGIN) readonly buffer EntryBegin { uint entry_begin[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_GRADIENTS_2D) readonly buffer Gradients2D { float gradients_2d[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_PARAM_GRADIENTS) buffer ParamGradients { GaussianParams param_gradients[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_MEAN2D_GRADIENTS) writeonly buffer Mean2dGradients { vec2 mean2d_gradients[]; };
layout(std430, binding = SPLAT_PBWD_BINDING_POSE_TERMS) writeonly buffer PoseTerms { float pose_terms[]; };
layout(push_constant) uniform Push { SplatBackwardPush pc; };

// d R(qn) / d qn contracted with dL/dR (G[c][r] = dL/dR(r, c)), then through qn = q / |q|.
vec4 quaternion_gradient(vec4 qn, float q_norm, mat3 G) {
  const float w = qn.x, x = qn.y, y = qn.z, z = qn.w;
#define g(r, c) G[c][r]
  vec4 gn;
  gn.x = 2.0 * (-z * g(0, 1) + y * g(0, 2) + z * g(1, 0) - x * g(1, 2) - y * g(2, 0) + x * g(2, 1));
  gn.y = 2.0 * (y * g(0, 1) + z * g(0, 2) + y * g(1, 0) - 2.0 * x * g(1, 1) - w * g(1, 2) + z * g(2, 0) + w * g(2, 1) -
                2.0 * x * g(2, 2));
  gn.z = 2.0 * (-2.0 * y * g(0, 0) + x * g(0, 1) + w * g(0, 2) + x * g(1, 0) + z * g(1, 2) - w * g(2, 0) + z * g(2, 1) -
                2.0 * y * g(2, 2));
  gn.w = 2.0 * (-2.0 * z * g(0, 0) - w * g(0, 1) + x * g(0, 2) + w * g(1, 0) - 2.0 * z * g(1, 1) + y * g(1, 2) +
                x * g(2, 0) + y * g(2, 1));
#undef g
  return (gn - qn * dot(qn, gn)) / q_norm;
}

vec3 vee(mat3 a) { return vec3(a[1][2], a[2][0], a[0][1]); }  // of an antisymmetric matrix

void write_pose_terms(uint i, vec3 rho, vec3 theta) {
  const uint n = pc.camera.gaussian_count;
  for (uint c = 0; c < 3; ++c) {
    pose_terms[c * n + i] = rho[c];
    pose_terms[(c + 3) * n + i] = theta[c];
  }
}

void main() {
  const uint i = linear_group_id() * SPLAT_WORKGROUP_SIZE + gl_LocalInvocationIndex;
  if (i >= pc.camera.gaussian_count) return;
  const ProjectedGaussian pr = projected[i];
  if (pr.radius == 0u) {  // culled: no gradient
    mean2d_gradients[i] = vec2(0.0);
    write_pose_terms(i, vec3(0.0), vec3(0.0));
    return;
  }

  float g2[SPLAT_GRAD2D_FLOATS] = float[](0, 0, 0, 0, 0, 0, 0, 0);
  if (ACCUMULATION == SPLAT_ACCUMULATE_ENTRY_SLOTS) {
    const uint begin = entry_begin[i];
    for (uint e = begin; e < begin + pr.tiles_touched; ++e)
      for (uint c = 0; c < SPLAT_GRAD2D_FLOATS; ++c) g2[c] += gradients_2d[e * SPLAT_GRAD2D_FLOATS + c];
  } else {
    for (uint c = 0; c < SPLAT_GRAD2D_FLOATS; ++c) g2[c] = gradients_2d[i * SPLAT_GRAD2D_FLOATS + c];
  }
  const vec2 g_mean = vec2(g2[SPLAT_GRAD2D_MEAN_X], g2[SPLAT_GRAD2D_MEAN_Y]);

  const GaussianParams g = gaussians[i];
  const mat3 W = camera_rotation(pc.camera);
  const vec3 mu = vec3(g.mean_x, g.mean_y, g.mean_z);
  const vec3 p = W * mu + camera_translation(pc.camera);
  const vec4 q = vec4(g.rot_w, g.rot_x, g.rot_y, g.rot_z);
  const float q_norm = length(q);
  const vec4 qn = q / q_norm;
  const mat3 R = rotation_from_quaternion(qn);
  const vec3 scale = exp(vec3(g.log_scale_x, g.log_scale_y, g.log_scale_z));
  const mat3 M = R * mat3(scale.x, 0, 0, 0, scale.y, 0, 0, 0, scale.z);
  const mat3 sigma_c = W * (M * transpose(M)) * transpose(W);

  const float fx = pc.camera.fx, fy = pc.camera.fy;
  const float x = p.x, y = p.y, z = p.z;
  const vec2 lim = tangent_limits(pc.camera);
  const bool clamped_x = x / z < -lim.x || x / z > lim.x;
  const bool clamped_y = y / z < -lim.y || y / z > lim.y;
  const float tx = clamp(x / z, -lim.x, lim.x) * z;
  const float ty = clamp(y / z, -lim.y, lim.y) * z;
  const float z2 = z * z, z3 = z2 * z;
  const mat3x2 J = mat3x2(fx / z, 0.0, 0.0, fy / z, -fx * tx / z2, -fy * ty / z2);

  // Mean and depth.
  vec3 g_p = vec3(g_mean.x * fx / z, g_mean.y * fy / z,
                  g2[SPLAT_GRAD2D_DEPTH] - (g_mean.x * fx * x + g_mean.y * fy * y) / z2);

  // Conic -> Sigma2D -> (Sigma_c, J).
  const mat2 C = mat2(pr.conic_a, pr.conic_b, pr.conic_b, pr.conic_c);
  const float gb = 0.5 * g2[SPLAT_GRAD2D_CONIC_B];
  const mat2 G_conic = mat2(g2[SPLAT_GRAD2D_CONIC_A], gb, gb, g2[SPLAT_GRAD2D_CONIC_C]);
  const mat2 G_cov2d = -(C * G_conic * C);
  const mat3 G_sigma_c = transpose(J) * G_cov2d * J;
  const mat3x2 G_J = 2.0 * G_cov2d * J * sigma_c;  // G_J[c][r] = dL/dJ(r, c)
  const float dL_dtx = G_J[2][0] * (-fx / z2), dL_dty = G_J[2][1] * (-fy / z2);
  float g_z = G_J[0][0] * (-fx / z2) + G_J[1][1] * (-fy / z2) + G_J[2][0] * (2.0 * fx * tx / z3) +
              G_J[2][1] * (2.0 * fy * ty / z3);
  if (clamped_x) g_z += dL_dtx * tx / z; else g_p.x += dL_dtx;
  if (clamped_y) g_z += dL_dty * ty / z; else g_p.y += dL_dty;
  g_p.z += g_z;

  // Sigma_c -> Sigma -> (R, S) -> (q, log s).
  const mat3 G_sigma = transpose(W) * G_sigma_c * W;
  const mat3 G_M = 2.0 * G_sigma * M;
  const mat3 G_R = G_M * mat3(scale.x, 0, 0, 0, scale.y, 0, 0, 0, scale.z);
  const mat3 Rt_GM = transpose(R) * G_M;
  const vec4 g_q = quaternion_gradient(qn, q_norm, G_R);
  const vec3 g_mu = transpose(W) * g_p;

  const float opacity = pr.opacity;
  GaussianParams acc = param_gradients[i];
  acc.mean_x += g_mu.x;
  acc.mean_y += g_mu.y;
  acc.mean_z += g_mu.z;
  acc.log_scale_x += Rt_GM[0][0] * scale.x;
  acc.log_scale_y += Rt_GM[1][1] * scale.y;
  acc.log_scale_z += Rt_GM[2][2] * scale.z;
  acc.rot_w += g_q.x;
  acc.rot_x += g_q.y;
  acc.rot_y += g_q.z;
  acc.rot_z += g_q.w;
  acc.opacity_logit += g2[SPLAT_GRAD2D_OPACITY] * opacity * (1.0 - opacity);
  if (0.5 + float(SPLAT_SH_C0) * g.f_dc > 0.0) acc.f_dc += g2[SPLAT_GRAD2D_INTENSITY] * float(SPLAT_SH_C0);
  param_gradients[i] = acc;

  mean2d_gradients[i] = g_mean;
  const mat3 K = sigma_c * G_sigma_c - G_sigma_c * sigma_c;
  write_pose_terms(i, g_p, cross(p, g_p) - 2.0 * vee(K));
}
