#version 460
// One Adam step over GaussianParams-shaped buffers (in place): per float,
//   m = beta1 m + (1 - beta1) g,  v = beta2 v + (1 - beta2) g^2,
//   p -= lr_group (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + eps)
// as torch.optim.Adam (3DGS). A Gaussian with a non-finite gradient component is skipped whole,
// moments included: one bad pixel in a backward pass must not poison its moments for ~1/(1-beta2)
// steps. With opacity_decay > 0 the opacity gradient also carries an L1 pull of the opacities
// towards 0, d/dlogit (decay sigmoid(logit)).
#extension GL_GOOGLE_include_directive : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_ADAM_BINDING_PARAMS) buffer Params { vec4 params[]; };
layout(std430, binding = OPTIM_ADAM_BINDING_GRADIENTS) readonly buffer Gradients { vec4 gradients[]; };
layout(std430, binding = OPTIM_ADAM_BINDING_FIRST_MOMENTS) buffer FirstMoments { vec4 first_moments[]; };
layout(std430, binding = OPTIM_ADAM_BINDING_SECOND_MOMENTS) buffer SecondMoments { vec4 second_moments[]; };
layout(push_constant) uniform Push { AdamPush pc; };

void main() {
  const uint i = optim_gaussian_index();
  if (i >= pc.count) return;
  const uint base = i * OPTIM_VEC4_PER_GAUSSIAN;
  vec4 g[OPTIM_VEC4_PER_GAUSSIAN];
  bool finite = true;
  for (uint j = 0; j < OPTIM_VEC4_PER_GAUSSIAN; ++j) {
    g[j] = gradients[base + j];
    finite = finite && all_finite(g[j]);
  }
  if (!finite) return;
  if (pc.opacity_decay != 0.0) {
    const float opacity = 1.0 / (1.0 + exp(-params[base + 2].z));
    g[2].z += pc.opacity_decay * opacity * (1.0 - opacity);
  }

  const vec4 lr[OPTIM_VEC4_PER_GAUSSIAN] = vec4[](
      vec4(pc.lr_means, pc.lr_means, pc.lr_means, pc.lr_log_scales),
      vec4(pc.lr_log_scales, pc.lr_log_scales, pc.lr_rotation, pc.lr_rotation),
      vec4(pc.lr_rotation, pc.lr_rotation, pc.lr_opacity, pc.lr_f_dc));
  for (uint j = 0; j < OPTIM_VEC4_PER_GAUSSIAN; ++j) {
    const vec4 m = pc.beta1 * first_moments[base + j] + (1.0 - pc.beta1) * g[j];
    const vec4 v = pc.beta2 * second_moments[base + j] + (1.0 - pc.beta2) * (g[j] * g[j]);
    first_moments[base + j] = m;
    second_moments[base + j] = v;
    params[base + j] -= lr[j] * (m * pc.inv_bias_correction1) / (sqrt(v * pc.inv_bias_correction2) + pc.epsilon);
  }
}
