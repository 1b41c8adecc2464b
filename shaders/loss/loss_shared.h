#ifndef E2EGS_SHADERS_LOSS_LOSS_SHARED_H
#define E2EGS_SHADERS_LOSS_LOSS_SHARED_H
// Event synthesis and the E2EGS loss with its backward pass, in the conventions of the CPU oracle
// tests/reference/loss_reference.hpp (lin-log / log transforms, edge-weighted L2 with
// w = 1 + beta M, optionally a share of it on the maps blurred by SSIM's window, 11 x 11 Gaussian
// SSIM with zero padding, |Omega| normalisation).
//
// Three kernels per evaluation, each over LOSS_TILE x LOSS_TILE pixel tiles:
//   forward   E_hat = L(I1) - L(I0) (recomputed on the tile's 5 px halo), mask, the five
//             statistics blurred separably in shared memory, per-pixel SSIM and its partials
//             (and the blurred L2's, from the same blurred means);
//             writes the pixel and term scratch and one partial sum per tile
//   finalize  one workgroup sums the tile partials in a fixed order into one LossResult slot:
//             deterministic, no float atomics, |Omega| an exact integer count
//   backward  blurs the three SSIM (+ blurred L2) partial planes (the zero-padded symmetric blur is its own
//             adjoint), adds the L2 term, divides by |Omega| read from the result slot, and
//             writes dL/dI0, dL/dI1 through L'
//
// Scratch is interleaved per pixel (vec2, vec4) and each blur work item produces LOSS_BLOCK
// outputs from registers: on CPU devices (lavapipe) every buffer or shared-memory access is a
// loop over the SIMD lanes, so the number of accesses, not the arithmetic, sets the speed.
//
// Buffers bind from an offset rounded down to 256 bytes (the largest minStorageBufferOffsetAlignment
// Vulkan allows) and the kernels add the remaining element offset from the push constants: plane
// offsets such as width * height * 4 need not meet a device's alignment.

#include "common/shared.h"

#define LOSS_TILE 16
#define LOSS_WORKGROUP_SIZE (LOSS_TILE * LOSS_TILE)
#define LOSS_SSIM_RADIUS 5
#define LOSS_BLOCK 4  // outputs per work item in each blur pass (divides LOSS_TILE)
#define LOSS_SSIM_TAPS (2 * LOSS_SSIM_RADIUS + 1)
#define LOSS_SSIM_C1 (0.01 * 0.01)
#define LOSS_SSIM_C2 (0.03 * 0.03)
#define LOSS_FINALIZE_WORKGROUP_SIZE 256
#define LOSS_MAX_SUBGROUPS (LOSS_WORKGROUP_SIZE / 4)  // the engine requires subgroups of >= 4
#define LOSS_MAX_SHARED_BYTES 16384                   // Vulkan's minimum maxComputeSharedMemorySize

// LossTransform::log_mode
#define LOSS_LOG_LINLOG 0u  // x = 255 I; x ln(20) / 20 below x = 20, ln x from 20 up
#define LOSS_LOG_PLAIN 1u   // log(epsilon + I)
#define LOSS_LINLOG_KNEE 20.0  // on the 0..255 scale

// Scratch, row-major per pixel:
//   pixels: vec2 (E_hat, m), m = 1.0 where the pixel counts, 0.0 where not
//   terms:  vec4 (m 2 (1 - gamma) w (E_hat - E) (not blurred in backward), then three channels
//           blurred in backward: -m dS/dmu_b, -m dS/ds_bb, -m dS/ds_ab, scaled and with the
//           blurred L2's m 2 gamma kappa w (G*E_hat - G*E) added to the first (LossForwardPush),
//           |Omega| not yet divided out; then one vec4 per tile (sum of m w ((1 - gamma) (E_hat - E)^2
//           + gamma kappa (G*E_hat - G*E)^2), sum of m (1 - SSIM), sum of m, 0), the count exact in
//           float since a tile holds LOSS_WORKGROUP_SIZE pixels
#define LOSS_PIXEL_COMPONENTS 2
#define LOSS_TERM_COMPONENTS 4

// forward
#define LOSS_FORWARD_BINDING_INTENSITY0 0
#define LOSS_FORWARD_BINDING_INTENSITY1 1
#define LOSS_FORWARD_BINDING_ALPHA0 2
#define LOSS_FORWARD_BINDING_ALPHA1 3
#define LOSS_FORWARD_BINDING_EVENTS 4
#define LOSS_FORWARD_BINDING_EDGES 5
#define LOSS_FORWARD_BINDING_PIXELS 6
#define LOSS_FORWARD_BINDING_TERMS 7
// finalize
#define LOSS_FINALIZE_BINDING_TERMS 0
#define LOSS_FINALIZE_BINDING_RESULTS 1
// backward
#define LOSS_BACKWARD_BINDING_TERMS 0
#define LOSS_BACKWARD_BINDING_PIXELS 1
#define LOSS_BACKWARD_BINDING_EVENTS 2
#define LOSS_BACKWARD_BINDING_INTENSITY0 3
#define LOSS_BACKWARD_BINDING_INTENSITY1 4
#define LOSS_BACKWARD_BINDING_RESULTS 5
#define LOSS_BACKWARD_BINDING_GRAD0 6
#define LOSS_BACKWARD_BINDING_GRAD1 7

SHARED_BEGIN
// The intensity transform L and the SSIM window (normalised 11-tap Gaussian, sigma 1.5), the same
// for forward and backward.
struct LossTransform {
  uint log_mode;     // LOSS_LOG_*
  float knee;        // lin-log: I < knee exactly when 255 I < 20 in exact arithmetic
  float epsilon;     // log: L = log(epsilon + I)
  float taps[LOSS_SSIM_TAPS];
};

struct LossForwardPush {
  uint width, height;
  uint tiles_x;
  uint border;            // counted: border <= x < width - border, same for y
  float alpha_threshold;  // > 0: counted only where both alphas exceed it
  float beta;             // 0: the edge map is not read
  // Element offsets within the bound ranges (see the top of this file).
  uint intensity0, intensity1, alpha0, alpha1, events, edges;
  LossTransform transform;
  // The blurred L2 share (gamma, EventLossSettings::blur_share) and its kappa = 1 / sum(taps^2).
  float blur_share, blur_gain;
  // The blurred channels t.y, t.z, t.w hold ssim_partials * (SSIM's partials) + blurred_partials *
  // (the blurred L2's); backward multiplies them by LossBackwardPush::blurred_scale. lambda > 0:
  // 1, (1 - lambda) / lambda and lambda, so that gamma = 0 gives the plain loss bit for bit;
  // lambda = 0: 0, 1 and 1.
  float ssim_partials, blurred_partials;
};

struct LossBackwardPush {
  uint width, height;
  float lambda;
  float weight;  // multiplies both gradients (e.g. 1 / windows)
  uint slot;     // LossResult whose |Omega| normalises the gradients
  uint intensity0, intensity1, events, grad0, grad1;  // element offsets
  LossTransform transform;
  float blurred_scale;  // of the blurred channels (LossForwardPush::ssim_partials)
};

struct LossFinalizePush {
  uint pixels;  // tile sums start at terms[pixels]
  uint tiles;
  uint slot;
  float lambda;
};

// One loss evaluation; |Omega| = 0 gives zeros everywhere.
struct LossResult {
  float total;   // (1 - lambda) edge + lambda dssim
  float edge;    // L_edge
  float dssim;   // L_dssim = 1 - mean SSIM over Omega
  uint pixels;   // |Omega|, exact
};
SHARED_END
SHARED_CHECK_SIZE(LossTransform, 56);
SHARED_CHECK_OFFSET(LossTransform, taps, 12);
SHARED_CHECK_SIZE(LossForwardPush, 120);
SHARED_CHECK_OFFSET(LossForwardPush, intensity0, 24);
SHARED_CHECK_OFFSET(LossForwardPush, transform, 48);
SHARED_CHECK_OFFSET(LossForwardPush, blur_share, 104);
SHARED_CHECK_SIZE(LossBackwardPush, 100);
SHARED_CHECK_OFFSET(LossBackwardPush, transform, 40);
SHARED_CHECK_OFFSET(LossBackwardPush, blurred_scale, 96);
SHARED_CHECK_SIZE(LossFinalizePush, 16);
SHARED_CHECK_SIZE(LossResult, 16);
SHARED_CHECK_OFFSET(LossResult, pixels, 12);

#endif
