#ifndef E2EGS_SHADERS_OPTIM_OPTIM_COMMON_GLSL
#define E2EGS_SHADERS_OPTIM_OPTIM_COMMON_GLSL
// Helpers of the optimiser's kernels. Include after optim_shared.h and common/compute.glsl.

uint optim_gaussian_index() { return linear_group_id() * OPTIM_WORKGROUP_SIZE + gl_LocalInvocationIndex; }

// isinf/isnan rather than a magnitude test: finite values near FLT_MAX are legitimate.
bool all_finite(vec4 v) { return !any(isnan(v)) && !any(isinf(v)); }

#endif
