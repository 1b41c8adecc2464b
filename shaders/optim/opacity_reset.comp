#version 460
// Opacity reset (3DGS, every 3000 iterations): opacity_logit = min(opacity_logit, logit(max)),
// and the opacity moments of every Gaussian zeroed, as 3DGS replaces the whole opacity tensor in
// its optimiser: stale moments would push the reset opacities straight back.
#extension GL_GOOGLE_include_directive : require

#include "optim/optim_shared.h"
#include "common/compute.glsl"
#include "optim/optim_common.glsl"

layout(local_size_x = OPTIM_WORKGROUP_SIZE) in;
layout(std430, binding = OPTIM_RESET_BINDING_PARAMS) buffer Params { GaussianParams params[]; };
layout(std430, binding = OPTIM_RESET_BINDING_FIRST_MOMENTS) buffer FirstMoments { GaussianParams first_moments[]; };
layout(std430, binding = OPTIM_RESET_BINDING_SECOND_MOMENTS) buffer SecondMoments { GaussianParams second_moments[]; };
layout(push_constant) uniform Push { OpacityResetPush pc; };

void main() {
  const uint i = optim_gaussian_index();
  if (i >= pc.count) return;
  // min() of a NaN logit is undefined in GLSL; keep NaN visible instead of hiding it.
  const float logit = params[i].opacity_logit;
  if (logit > pc.max_opacity_logit) params[i].opacity_logit = pc.max_opacity_logit;
  first_moments[i].opacity_logit = 0.0;
  second_moments[i].opacity_logit = 0.0;
}
