#ifndef E2EGS_SHADERS_OPTIM_OPTIM_SHARED_H
#define E2EGS_SHADERS_OPTIM_OPTIM_SHARED_H
// The Gaussian scene's optimiser on the GPU: Adam over GaussianParams (splat/splat_shared.h),
// densification statistics, densify + prune with compaction, opacity reset. Conventions are those
// of the CPU oracle (tests/reference/optim_reference.hpp) and of host/gpu/gaussian_optimizer.hpp.
//
// Gradients and both Adam moments use GaussianParams' layout. The kernels read a GaussianParams as
// three vec4 (OPTIM_VEC4_PER_GAUSSIAN): lane k of vec4 j is float 4j+k of the struct, so the
// learning-rate groups per lane are (means x3, log-scale) (log-scale x2, rotation x2)
// (rotation x2, opacity, f_dc).

#include "common/shared.h"
#include "splat/splat_shared.h"

#define OPTIM_WORKGROUP_SIZE 256
#define OPTIM_VEC4_PER_GAUSSIAN 3

// adam
#define OPTIM_ADAM_BINDING_PARAMS 0
#define OPTIM_ADAM_BINDING_GRADIENTS 1
#define OPTIM_ADAM_BINDING_FIRST_MOMENTS 2
#define OPTIM_ADAM_BINDING_SECOND_MOMENTS 3
// density_stats
#define OPTIM_STATS_BINDING_PROJECTED 0
#define OPTIM_STATS_BINDING_MEAN2D_GRADIENT 1
#define OPTIM_STATS_BINDING_STATS 2
// opacity_reset
#define OPTIM_RESET_BINDING_PARAMS 0
#define OPTIM_RESET_BINDING_FIRST_MOMENTS 1
#define OPTIM_RESET_BINDING_SECOND_MOMENTS 2
// densify_classify
#define OPTIM_CLASSIFY_BINDING_PARAMS 0
#define OPTIM_CLASSIFY_BINDING_STATS 1
#define OPTIM_CLASSIFY_BINDING_DECISIONS 2
#define OPTIM_CLASSIFY_BINDING_GROW_FLAGS 3
#define OPTIM_CLASSIFY_BINDING_COUNTERS 4
// densify_resolve
#define OPTIM_RESOLVE_BINDING_DECISIONS 0
#define OPTIM_RESOLVE_BINDING_GROW_RANKS 1
#define OPTIM_RESOLVE_BINDING_OUTPUT_COUNTS 2
#define OPTIM_RESOLVE_BINDING_COUNTERS 3
// densify_scatter
#define OPTIM_SCATTER_BINDING_DECISIONS 0
#define OPTIM_SCATTER_BINDING_OFFSETS 1
#define OPTIM_SCATTER_BINDING_PARAMS 2
#define OPTIM_SCATTER_BINDING_FIRST_MOMENTS 3
#define OPTIM_SCATTER_BINDING_SECOND_MOMENTS 4
#define OPTIM_SCATTER_BINDING_OUT_PARAMS 5
#define OPTIM_SCATTER_BINDING_OUT_FIRST_MOMENTS 6
#define OPTIM_SCATTER_BINDING_OUT_SECOND_MOMENTS 7

// What densify does with one source Gaussian; it emits OPTIM_OUTPUTS_OF(decision) Gaussians.
#define OPTIM_DECISION_PRUNE 0u  // removed
#define OPTIM_DECISION_KEEP 1u   // copied with its moments
#define OPTIM_DECISION_CLONE 2u  // copied with its moments, followed by a bit-exact copy with zero moments
#define OPTIM_DECISION_SPLIT 3u  // replaced by two sampled children with zero moments
#define OPTIM_OUTPUTS_OF(decision) ((decision) == OPTIM_DECISION_PRUNE ? 0u : ((decision) == OPTIM_DECISION_KEEP ? 1u : 2u))

// Counters written by the densify kernels (uint each).
#define OPTIM_COUNTER_PRUNED 0
#define OPTIM_COUNTER_CLONED 1
#define OPTIM_COUNTER_SPLIT 2
#define OPTIM_COUNTER_DENIED 3  // growth candidates left unchanged because the capacity was reached
#define OPTIM_COUNTERS 4

// Normals drawn per split child (Box-Muller pairs: 2 pairs give the 3 needed).
#define OPTIM_SPLIT_CHILDREN 2u
#define OPTIM_NORMALS_PER_CHILD 4u

#ifdef __cplusplus
#define OPTIM_FUNCTION inline
#else
#define OPTIM_FUNCTION
#endif

SHARED_BEGIN
struct AdamPush {
  float lr_means, lr_log_scales, lr_rotation, lr_opacity, lr_f_dc;
  float beta1, beta2, epsilon;
  float inv_bias_correction1;  // 1 / (1 - beta1^step), from the host in double
  float inv_bias_correction2;  // 1 / (1 - beta2^step)
  uint count;
  // The gradient of opacity_decay x sum_i sigmoid(opacity logit_i), added to each Gaussian's
  // opacity gradient before the step (an L1 pull of the opacities towards 0; 0: off).
  float opacity_decay;
};

// Per Gaussian, since the last reset.
struct GaussianStats {
  float gradient_norm_sum;  // sum over visible renders of |scaled screen-space mean gradient|
  uint visible_count;       // renders in which radius > 0
  uint max_radius;          // largest screen radius seen, pixels
};

struct DensityStatsPush {
  // Multiplies the pixel gradient's x and y before the norm (3DGS thresholds NDC gradients:
  // width / 2 and height / 2).
  float gradient_scale_x, gradient_scale_y;
  uint count;
  uint reserved;
};

struct OpacityResetPush {
  float max_opacity_logit;
  uint count;
};

// Shared by densify_classify, densify_resolve and densify_scatter. Thresholds arrive in the form
// the kernels compare against, so that no transcendental function decides anything on the GPU.
struct DensifyPush {
  uint count;     // source Gaussians
  uint capacity;  // most Gaussians the output may hold
  float gradient_threshold;       // grow when gradient_norm_sum >= threshold * visible_count
  float prune_opacity_logit;      // prune when opacity_logit < this (-inf: never)
  float clone_log_scale;          // clone when max log-scale <= this, split otherwise
  float max_world_log_scale;      // prune when max log-scale > this (+inf: never)
  uint max_screen_radius;         // prune when max_radius > this (0: never)
  float split_log_scale_shrink;   // children's log-scale = source's - this
  uint seed_lo, seed_hi, step;
  uint reserved;
};

// Counter-based random numbers: a pure function of (seed, step, Gaussian index, draw), so a
// densify step is reproducible on any device and in the CPU oracle, which includes this header.
// The integer mixer is Chris Wellons' lowbias32.
OPTIM_FUNCTION uint optim_hash(uint x) {
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}

OPTIM_FUNCTION uint optim_random_key(uint seed_lo, uint seed_hi, uint step, uint index) {
  return optim_hash(optim_hash(optim_hash(optim_hash(seed_lo) ^ seed_hi) ^ step) ^ index);
}

OPTIM_FUNCTION uint optim_random_bits(uint key, uint draw) { return optim_hash(key ^ optim_hash(draw + 0x9e3779b9u)); }

// Uniform in (0, 1] on a 2^-24 grid: never 0, so Box-Muller's log stays finite.
OPTIM_FUNCTION float optim_uniform(uint bits) { return float((bits >> 8u) + 1u) * 5.9604644775390625e-8f; }
SHARED_END
SHARED_CHECK_SIZE(AdamPush, 48);
SHARED_CHECK_OFFSET(AdamPush, count, 40);
SHARED_CHECK_OFFSET(AdamPush, opacity_decay, 44);
SHARED_CHECK_SIZE(GaussianStats, 12);
SHARED_CHECK_SIZE(DensityStatsPush, 16);
SHARED_CHECK_SIZE(OpacityResetPush, 8);
SHARED_CHECK_SIZE(DensifyPush, 48);
SHARED_CHECK_OFFSET(DensifyPush, seed_lo, 32);
#ifdef __cplusplus
static_assert(sizeof(e2egs::shared::GaussianParams) == OPTIM_VEC4_PER_GAUSSIAN * 16,
              "the optimiser's kernels read a GaussianParams as OPTIM_VEC4_PER_GAUSSIAN vec4");
#endif

#endif
