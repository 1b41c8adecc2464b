#ifndef E2EGS_SHADERS_SPLAT_SPLAT_SHARED_H
#define E2EGS_SHADERS_SPLAT_SPLAT_SHARED_H
// Forward Gaussian splatting (grayscale), in the conventions of the CPU oracle
// (tests/reference/splat_reference.hpp): OpenCV pinhole with integer pixel centres, world-to-camera
// pose, EWA projection with tangent clamping and 0.3 px dilation, front-to-back compositing with
// alpha >= 1/255, alpha <= 0.99 and termination before T falls below 1e-4.
//
// Pipeline: project (per Gaussian: 2D mean, conic, radius, tile count, depth key) -> radix sort of
// Gaussians by depth -> gather tile counts in depth order -> scan -> emit one entry per touched
// tile, in depth order (entry e: tile key, Gaussian id, and e itself as the sort payload) ->
// stable radix sort by tile id (only ceil(log2 tiles) bits) -> tile ranges -> rasterise each
// tile (TILE x TILE pixels, one workgroup) from shared-memory batches.
//
// Backward (splat_backward_shared.h): the rasteriser's VJP walks each tile back to front and
// reduces every entry's gradient over the tile's pixels; the projection's VJP turns the
// per-Gaussian 2D gradients into parameter and camera-pose gradients. A Gaussian's entries are
// contiguous in emission order ([entry_begin, entry_begin + tiles_touched)), which is why the sort
// payload is the emission index: per-entry gradients can then be summed per Gaussian in a fixed
// order, without float atomics.

#include "common/shared.h"

// The tile's edge, in pixels: a specialisation constant (splat/tile.glsl) of every kernel that
// bins or walks tiles, one value per renderer (host/gpu/splat_renderer.hpp). Smaller tiles list
// more entries and evaluate fewer pixel-entry pairs that miss.
#define SPLAT_TILE_CONSTANT_ID 8
#define SPLAT_TILE_DEFAULT 16
#define SPLAT_TILE_MIN 8
#define SPLAT_TILE_MAX 16
#define SPLAT_WORKGROUP_SIZE 256

#define SPLAT_NEAR_PLANE 0.01
#define SPLAT_TANGENT_CLAMP 1.3
#define SPLAT_DILATION 0.3
#define SPLAT_MAX_ALPHA 0.99
#define SPLAT_MIN_ALPHA (1.0 / 255.0)
#define SPLAT_MIN_TRANSMITTANCE 1e-4
#define SPLAT_SH_C0 0.28209479177387814

// project
#define SPLAT_PROJECT_BINDING_GAUSSIANS 0
#define SPLAT_PROJECT_BINDING_PROJECTED 1
#define SPLAT_PROJECT_BINDING_DEPTH_KEYS 2
#define SPLAT_PROJECT_BINDING_DEPTH_ORDER 3
// gather_tile_counts
#define SPLAT_GATHER_BINDING_PROJECTED 0
#define SPLAT_GATHER_BINDING_DEPTH_ORDER 1
#define SPLAT_GATHER_BINDING_COUNTS 2
// emit_intersections
#define SPLAT_EMIT_BINDING_PROJECTED 0
#define SPLAT_EMIT_BINDING_DEPTH_ORDER 1
#define SPLAT_EMIT_BINDING_OFFSETS 2
#define SPLAT_EMIT_BINDING_TILE_KEYS 3
#define SPLAT_EMIT_BINDING_ENTRY_IDS 4        // sort payload: the emission index
#define SPLAT_EMIT_BINDING_ENTRY_GAUSSIANS 5  // Gaussian of each emission index
#define SPLAT_EMIT_BINDING_ENTRY_BEGIN 6      // first emission index of each Gaussian
// tile_ranges
#define SPLAT_RANGES_BINDING_TILE_KEYS 0
#define SPLAT_RANGES_BINDING_RANGES 1
// rasterize
#define SPLAT_RASTER_BINDING_PROJECTED 0
#define SPLAT_RASTER_BINDING_RANGES 1
#define SPLAT_RASTER_BINDING_ENTRY_IDS 2
#define SPLAT_RASTER_BINDING_ENTRY_GAUSSIANS 3
#define SPLAT_RASTER_BINDING_IMAGE 4

// Depth key of culled Gaussians: sorts after every visible one (positive floats order as uints).
#define SPLAT_CULLED_DEPTH_KEY 0xFFFFFFFFu

SHARED_BEGIN
// Pre-activation parameters, as stored in a 3DGS PLY (grayscale: one DC coefficient).
struct GaussianParams {
  float mean_x, mean_y, mean_z;
  float log_scale_x, log_scale_y, log_scale_z;
  float rot_w, rot_x, rot_y, rot_z;  // unnormalised quaternion
  float opacity_logit;
  float f_dc;
};

struct ProjectedGaussian {
  float mean_x, mean_y;             // pixels
  float conic_a, conic_b, conic_c;  // inverse 2D covariance [a b; b c]
  float depth;                      // camera z
  float opacity;                    // sigmoid(logit)
  float intensity;                  // max(0, 0.5 + C0 f_dc)
  uint radius;                      // pixels; 0: culled
  uint tiles_touched;
  uint reserved[2];
};

struct SplatCameraPush {
  float rotation[9];  // R_cw, row-major
  float translation[3];
  float fx, fy, cx, cy;
  uint width, height;
  uint tiles_x, tiles_y;
  uint gaussian_count;
  float background;
  uint image_plane_stride;  // floats between image planes: pixels rounded up to SPLAT_PLANE_ALIGNMENT
  uint reserved;
};

struct TileRange {
  uint begin;
  uint end;
};

// Per-pixel outputs, one plane each: image[plane * image_plane_stride + pixel]. Planes start at
// multiples of 256 bytes, the largest minStorageBufferOffsetAlignment Vulkan allows, so that each
// plane can be bound on its own (the loss reads the intensity and alpha planes).
#define SPLAT_IMAGE_INTENSITY 0
#define SPLAT_IMAGE_ALPHA 1
#define SPLAT_IMAGE_DEPTH 2          // sum of z alpha T (divide by alpha for the expected depth)
#define SPLAT_IMAGE_TRANSMITTANCE 3  // final T
#define SPLAT_IMAGE_LAST 4           // one past the last range entry used (uint bits), for backward
#define SPLAT_IMAGE_PLANES 5
#define SPLAT_PLANE_ALIGNMENT 64  // floats
SHARED_END
SHARED_CHECK_SIZE(GaussianParams, 48);
SHARED_CHECK_SIZE(ProjectedGaussian, 48);
SHARED_CHECK_OFFSET(ProjectedGaussian, radius, 32);
SHARED_CHECK_SIZE(SplatCameraPush, 96);
SHARED_CHECK_OFFSET(SplatCameraPush, width, 64);
SHARED_CHECK_SIZE(TileRange, 8);

#ifdef __cplusplus
namespace e2egs::shared {
// The tile edges the kernels are built for (SPLAT_TILE_MIN to SPLAT_TILE_MAX pixels, a power of
// two), for the renderer, the configuration and the CLI to check up front.
constexpr bool splat_tile_size_supported(uint size) noexcept {
  return size >= SPLAT_TILE_MIN && size <= SPLAT_TILE_MAX && (size & (size - 1)) == 0;
}
static_assert(splat_tile_size_supported(SPLAT_TILE_DEFAULT) && splat_tile_size_supported(SPLAT_TILE_MIN) &&
              splat_tile_size_supported(SPLAT_TILE_MAX), "the default and the bounds must be powers of two");
}  // namespace e2egs::shared
#endif

#endif
