#ifndef E2EGS_SHADERS_SPLAT_SPLAT_BACKWARD_SHARED_H
#define E2EGS_SHADERS_SPLAT_SPLAT_BACKWARD_SHARED_H
// Backward (VJP) of the forward splatting in splat_shared.h, in the gradient conventions of the
// CPU oracle (tests/reference/splat_reference.hpp): exact derivatives of the forward function, no
// gradient through clamped branches (alpha = 0.99, intensity = 0, the tangent clamp in x/z),
// conic gradients for the three parameters (a, b, c), pose gradients for the left perturbation
// T_cw <- Exp(delta) T_cw, delta = [rho; theta].
//
// rasterize_backward: one workgroup per tile walks the tile's entries back to front (T recovered
// as T / (1 - alpha)), every pixel computes its share of each entry's 2D gradient, and the
// workgroup sums the shares (subgroup sums, then a fixed-order sum over subgroups). Where the sum
// goes depends on the variant:
//   rasterize_backward        writes it to the entry's slot (8 floats per entry); the projection
//                             VJP sums a Gaussian's slots in entry order: deterministic, no atomics;
//   rasterize_backward_atomic adds it to the Gaussian's 8 accumulators with float atomics;
//   rasterize_backward_cas    the same with a compare-and-swap loop, for devices without float
//                             atomic add.
// project_backward: per Gaussian, 2D gradients -> parameter gradients (ADDED to the gradient
// buffer, so several renders accumulate), screen-space mean gradient (for densification), and
// the Gaussian's share of the pose gradient; pose_reduce sums the shares in a fixed order.

#include "splat/splat_shared.h"

// Per-entry / per-Gaussian 2D gradient layout (floats).
#define SPLAT_GRAD2D_MEAN_X 0
#define SPLAT_GRAD2D_MEAN_Y 1
#define SPLAT_GRAD2D_CONIC_A 2
#define SPLAT_GRAD2D_CONIC_B 3
#define SPLAT_GRAD2D_CONIC_C 4
#define SPLAT_GRAD2D_OPACITY 5
#define SPLAT_GRAD2D_INTENSITY 6
#define SPLAT_GRAD2D_DEPTH 7
#define SPLAT_GRAD2D_FLOATS 8

// The rasteriser's VJP reduces this many consecutive entries between two workgroup barriers.
#define SPLAT_BACKWARD_CHUNK 8
// Specialisation constants of rasterize_backward: 0 subgroups per workgroup, 1 the subgroup sums
// below, 2 pixels per invocation (a power of two up to TILE: their shares of an entry's gradient add up in
// registers before the subgroup sums, so a tile needs that many times fewer cross-lane sums and
// partials, at that many times fewer invocations), 3 the workgroup's invocations (TILE x TILE /
// pixels, 1-D, whole subgroups; a workgroup size must be a constant of its own),
// SPLAT_TILE_CONSTANT_ID the tile (splat/tile.glsl).

// How rasterize_backward sums an entry's 8 gradient components over a subgroup (spec constant 1):
// one butterfly that leaves component c in lane c (needs >= 8 lanes), or one reduction per component.
#define SPLAT_SUBGROUP_SUMS_BUTTERFLY 0
#define SPLAT_SUBGROUP_SUMS_PER_COMPONENT 1

// Which 2D-gradient accumulation the projection VJP reads (spec constant 0 of project_backward).
#define SPLAT_ACCUMULATE_ENTRY_SLOTS 0
#define SPLAT_ACCUMULATE_PER_GAUSSIAN 1

// rasterize_backward (all variants)
#define SPLAT_RBWD_BINDING_PROJECTED 0
#define SPLAT_RBWD_BINDING_RANGES 1
#define SPLAT_RBWD_BINDING_ENTRY_IDS 2
#define SPLAT_RBWD_BINDING_ENTRY_GAUSSIANS 3
#define SPLAT_RBWD_BINDING_IMAGE 4           // the forward's planes (transmittance, last entry)
#define SPLAT_RBWD_BINDING_PIXEL_GRADIENTS 5 // dL/dintensity, dL/dalpha, dL/ddepth planes
#define SPLAT_RBWD_BINDING_GRADIENTS 6       // per entry (slots) or per Gaussian (atomic variants)
// project_backward
#define SPLAT_PBWD_BINDING_GAUSSIANS 0
#define SPLAT_PBWD_BINDING_PROJECTED 1
#define SPLAT_PBWD_BINDING_ENTRY_BEGIN 2
#define SPLAT_PBWD_BINDING_GRADIENTS_2D 3    // what rasterize_backward wrote
#define SPLAT_PBWD_BINDING_PARAM_GRADIENTS 4 // GaussianParams layout, accumulated
#define SPLAT_PBWD_BINDING_MEAN2D_GRADIENTS 5 // 2 floats per Gaussian, written
#define SPLAT_PBWD_BINDING_POSE_TERMS 6       // 6 planes of gaussian_count floats, written
// pose_reduce
#define SPLAT_POSE_BINDING_TERMS 0
#define SPLAT_POSE_BINDING_OUT 1
#define SPLAT_POSE_WORKGROUP_SIZE 256

// Pixel-gradient planes: intensity is plane 0, alpha plane 1, depth plane 2 of the buffer (planes
// image_plane_stride floats apart, as the forward's image); alpha
// and depth are read only when their bit is set in SplatBackwardPush::pixel_gradient_planes, so a
// one-plane buffer serves a loss on intensity alone.
#define SPLAT_PIXEL_GRADIENT_ALPHA 1u
#define SPLAT_PIXEL_GRADIENT_DEPTH 2u

SHARED_BEGIN
struct SplatBackwardPush {
  SplatCameraPush camera;
  uint pixel_gradient_planes;  // SPLAT_PIXEL_GRADIENT_* bits
  uint reserved[3];
};

struct PoseReducePush {
  uint gaussian_count;
  uint out_offset;  // first float of the 6-vector in the output buffer (binding offsets must be aligned)
  uint reserved[2];
};
SHARED_END
SHARED_CHECK_SIZE(SplatBackwardPush, 112);
SHARED_CHECK_OFFSET(SplatBackwardPush, pixel_gradient_planes, 96);
SHARED_CHECK_SIZE(PoseReducePush, 16);

#endif
