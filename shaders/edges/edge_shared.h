#ifndef E2EGS_SHADERS_EDGES_EDGE_SHARED_H
#define E2EGS_SHADERS_EDGES_EDGE_SHARED_H
// Edge map from patch-based temporal coherence on the GPU (reference: host/edges/edge_map.hpp).
// Images are float[plane][height][width], row-major; masks are uint 0/1 per pixel.
//
//   blur_rows, blur_cols   separable Gaussian, zero padding, taps[tap_offset .. + 2 radius + 1]
//   temporal_diff          D[t - 1] = |B[t] - B[t - 1]|, t = 1..T-1
//   check_maps             flags: bit 0 any non-zero input value, bit 1 any non-finite one
//   patch_variance         one thread per patch: max over t of the population variance of
//                          D[t] over the p x p patch (two compensated passes), and the peak,
//                          max over t and the patch of D[t]
//   raw_map                M_raw(x) = max over the edge patches P covering x (score > tau) of
//                          R(x) / sqrt(score(P)), R(x) = max_t D[t](x) when above the pixel
//                          gate, else 0; the covering patches found arithmetically from the
//                          origin lists
//   normalise              v /= peak when peak > 0 (peak from engine::Reduce MaxFloat)
//   keep                   kept = S > threshold
//   morph_rows, morph_cols binary dilation (max, outside 0) or erosion (min, outside 1)
//   closing_fill           M = S on kept; pixels closing added take the largest kept S in their
//                          (2r+1)^2 neighbourhood; 0 elsewhere
//
// Thresholds reach the kernels as floats rounded toward -inf from the host's double threshold,
// so that for every float v: v > threshold_float exactly when double(v) > threshold.

#include "common/shared.h"

#define EDGE_WORKGROUP_SIZE 256
#define EDGE_PATCH_WORKGROUP_SIZE 64

// blur_rows / blur_cols
#define EDGE_BLUR_BINDING_INPUT 0
#define EDGE_BLUR_BINDING_TAPS 1
#define EDGE_BLUR_BINDING_OUTPUT 2
// temporal_diff
#define EDGE_DIFF_BINDING_BLURRED 0
#define EDGE_DIFF_BINDING_DIFFS 1
// check_maps
#define EDGE_CHECK_BINDING_MAPS 0
#define EDGE_CHECK_BINDING_FLAGS 1
#define EDGE_CHECK_NONZERO 1u
#define EDGE_CHECK_NONFINITE 2u
// patch_variance
#define EDGE_VARIANCE_BINDING_DIFFS 0
#define EDGE_VARIANCE_BINDING_ORIGINS 1  // uint: x origins [columns], then y origins [rows]
#define EDGE_VARIANCE_BINDING_SCORES 2
#define EDGE_VARIANCE_BINDING_PEAKS 3
// raw_map
#define EDGE_RAW_BINDING_SCORES 0
#define EDGE_RAW_BINDING_ORIGINS 1
#define EDGE_RAW_BINDING_RAW 2
#define EDGE_RAW_BINDING_DIFFS 3
// normalise
#define EDGE_NORMALISE_BINDING_DATA 0
#define EDGE_NORMALISE_BINDING_PEAK 1
// keep
#define EDGE_KEEP_BINDING_SMOOTHED 0
#define EDGE_KEEP_BINDING_KEPT 1
// morph_rows / morph_cols
#define EDGE_MORPH_BINDING_INPUT 0
#define EDGE_MORPH_BINDING_OUTPUT 1
// closing_fill
#define EDGE_FILL_BINDING_SMOOTHED 0
#define EDGE_FILL_BINDING_KEPT 1
#define EDGE_FILL_BINDING_SUPPORT 2
#define EDGE_FILL_BINDING_MAP 3

SHARED_BEGIN
struct EdgeBlurPush {
  uint width;
  uint height;
  uint planes;
  uint radius;
  uint tap_offset;
};

struct EdgeDiffPush {
  uint pixels;
  uint diffs;  // T - 1
};

struct EdgeCheckPush {
  uint count;  // values in all maps
};

struct EdgePatchPush {
  uint width;
  uint height;
  uint patch_size;
  uint stride;
  uint columns;          // x origins, the border-aligned one included
  uint rows;             // y origins
  uint regular_columns;  // origins on the stride grid: k * stride, k < regular_columns
  uint regular_rows;
  uint diffs;            // T - 1
  float tau;             // edge patches: score > tau (raw_map)
  float gate;            // R = max_t D_t counts as 0 unless R > gate (raw_map)
};

struct EdgeNormalisePush {
  uint count;
};

struct EdgeKeepPush {
  uint pixels;
  float threshold;
};

struct EdgeMorphPush {
  uint width;
  uint height;
  uint radius;
  uint dilate;  // 1: max with outside 0; 0: min with outside 1
};

struct EdgeFillPush {
  uint width;
  uint height;
  uint radius;
};
SHARED_END
SHARED_CHECK_SIZE(EdgeBlurPush, 20);
SHARED_CHECK_SIZE(EdgeDiffPush, 8);
SHARED_CHECK_SIZE(EdgeCheckPush, 4);
SHARED_CHECK_SIZE(EdgePatchPush, 44);
SHARED_CHECK_OFFSET(EdgePatchPush, tau, 36);
SHARED_CHECK_OFFSET(EdgePatchPush, gate, 40);
SHARED_CHECK_SIZE(EdgeNormalisePush, 4);
SHARED_CHECK_SIZE(EdgeKeepPush, 8);
SHARED_CHECK_OFFSET(EdgeKeepPush, threshold, 4);
SHARED_CHECK_SIZE(EdgeMorphPush, 16);
SHARED_CHECK_SIZE(EdgeFillPush, 12);

#endif
