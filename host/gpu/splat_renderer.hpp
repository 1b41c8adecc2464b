#pragma once
// The forward Gaussian-splatting renderer on the GPU (shaders/splat/, conventions in
// splat_shared.h). A render has two phases around one host read: record_project (project,
// depth sort, count tile intersections), submit, finish_project (reads the intersection total and
// sizes the lists), record_rasterize (emit, tile sort, rasterise). A SplatFrame holds one render's
// device state, which the backward pass reads again; training keeps one frame per window end, so
// that both renders of a window and their backward share one submit.

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "engine/primitives/radix_sort.hpp"
#include "engine/primitives/scan.hpp"
#include "shaders/splat/splat_shared.h"

#include <Eigen/Geometry>

#include <vector>

namespace e2egs::host {

struct PinholeCamera {
  float fx = 1, fy = 1, cx = 0, cy = 0;
  uint32_t width = 0, height = 0;

  size_t pixels() const noexcept { return size_t{width} * height; }
  // Floats between the planes of a render's image (see SPLAT_PLANE_ALIGNMENT).
  size_t plane_stride() const noexcept {
    return (pixels() + SPLAT_PLANE_ALIGNMENT - 1) / SPLAT_PLANE_ALIGNMENT * SPLAT_PLANE_ALIGNMENT;
  }
};

// The edge of the square screen tiles the rasterisers bin and walk (SPLAT_TILE_MIN to
// SPLAT_TILE_MAX pixels, a power of two). 0: by device: 8 on CPU devices, where every invocation
// evaluates every entry of its tile in 8-wide vectors, so that the quarter-size tiles, with 2.4x
// the entries, evaluate fewer pairs that miss (1.2-1.3x a training iteration on lavapipe at 160x120
// and 346x260); 16 elsewhere, gsplat's tile, where the sort's entries and the threads a tile has
// weigh more (not measured: no GPU was lent). Throws EngineError for any other value
// (shared::splat_tile_size_supported).
uint32_t splat_tile_size(const engine::Context& context, uint32_t requested);

// Screen tiles of `size` pixels covering a width x height image.
struct TileGrid {
  uint32_t size, x, y;

  TileGrid(uint32_t tile_size, uint32_t width, uint32_t height) noexcept
      : size(tile_size), x((width + tile_size - 1) / tile_size), y((height + tile_size - 1) / tile_size) {}
  uint32_t count() const noexcept { return x * y; }
};

// Host copies of one render.
struct SplatImages {
  uint32_t width = 0, height = 0;
  std::vector<float> intensity, alpha, depth, transmittance;
  std::vector<uint32_t> last_entry;  // one past the last list entry each pixel used
};

// Expected depth per pixel: the composited z (images.depth) over the alpha it was composited with;
// 0 where nothing was hit (alpha 0).
std::vector<float> expected_depth(const SplatImages& images);

// One render's device state: per-Gaussian projection, tile lists and the image planes. Made by
// SplatRenderer::make_frame, for its tiles.
class SplatFrame {
 public:
  SplatFrame(const engine::Context& context, const PinholeCamera& camera, uint32_t max_gaussians,
             const TileGrid& tiles);

  const engine::Buffer& projected() const noexcept { return projected_; }
  const engine::Buffer& image() const noexcept { return image_; }
  // The intensity / alpha plane of image(), as a binding.
  engine::BufferRange intensity_plane() const;
  engine::BufferRange alpha_plane() const;

  uint32_t capacity() const noexcept { return capacity_; }
  uint32_t gaussian_count() const noexcept { return gaussian_count_; }
  uint32_t intersection_count() const noexcept { return intersections_; }
  const shared::SplatCameraPush& push() const noexcept { return push_; }
  const Eigen::Isometry3d& pose() const noexcept { return T_cw_; }
  const TileGrid& tiles() const noexcept { return tiles_; }

 private:
  friend class SplatRenderer;
  friend class SplatBackward;
  void reserve_intersections(uint32_t count);

  const engine::Context* context_;
  uint32_t capacity_;
  TileGrid tiles_;
  size_t plane_stride_;
  engine::Buffer projected_, depth_keys_, depth_order_, counts_, offsets_, entry_begin_, ranges_, image_, total_;
  uint32_t intersection_capacity_ = 0;
  engine::Buffer tile_keys_, entry_ids_, entry_gaussians_;
  uint32_t gaussian_count_ = 0, intersections_ = 0;
  shared::SplatCameraPush push_{};
  Eigen::Isometry3d T_cw_ = Eigen::Isometry3d::Identity();
};

class SplatRenderer {
 public:
  // tile_size: see splat_tile_size (0: by device).
  SplatRenderer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
                uint32_t max_gaussians, uint32_t tile_size = 0);

  const PinholeCamera& camera() const noexcept { return camera_; }
  uint32_t max_gaussians() const noexcept { return max_gaussians_; }
  const TileGrid& tiles() const noexcept { return tiles_; }
  // A frame for this renderer's camera, capacity and tiles (besides its own, frame()).
  SplatFrame make_frame() const { return SplatFrame(context_, camera_, max_gaussians_, tiles_); }

  // Phase 1 of a render of `count` GaussianParams seen from world-to-camera pose T_cw.
  void record_project(engine::CommandBatch& batch, SplatFrame& frame, const engine::Buffer& gaussians, uint32_t count,
                      const Eigen::Isometry3d& T_cw, float background) const;
  // After the batch with record_project was submitted: reads the intersection total.
  void finish_project(SplatFrame& frame);
  // Phase 2. Shares sort scratch between frames: a batch may hold several frames' phase 2, in order.
  void record_rasterize(engine::CommandBatch& batch, SplatFrame& frame);

  // Both phases, two submits.
  void render(SplatFrame& frame, const engine::Buffer& gaussians, uint32_t count, const Eigen::Isometry3d& T_cw,
              float background, engine::Profiler* profiler = nullptr);
  // Into the renderer's own frame.
  void render(const engine::Buffer& gaussians, uint32_t count, const Eigen::Isometry3d& T_cw, float background,
              engine::Profiler* profiler = nullptr) {
    render(frame_, gaussians, count, T_cw, background, profiler);
  }

  SplatImages download_images(const SplatFrame& frame) const;
  std::vector<shared::ProjectedGaussian> download_projected(const SplatFrame& frame, uint32_t count) const;
  SplatImages download_images() const { return download_images(frame_); }
  std::vector<shared::ProjectedGaussian> download_projected(uint32_t count) const {
    return download_projected(frame_, count);
  }
  uint32_t intersection_count() const noexcept { return frame_.intersection_count(); }
  const engine::Buffer& projected() const noexcept { return frame_.projected(); }
  const engine::Buffer& image() const noexcept { return frame_.image(); }
  const SplatFrame& frame() const noexcept { return frame_; }

 private:
  shared::SplatCameraPush push(const Eigen::Isometry3d& T_cw, uint32_t count, float background) const;

  const engine::Context& context_;
  PinholeCamera camera_;
  uint32_t max_gaussians_;
  TileGrid tiles_;
  engine::Scan scan_;
  engine::RadixSort sort_;
  const engine::ComputePipeline& project_;
  const engine::ComputePipeline& gather_;
  const engine::ComputePipeline& emit_;
  const engine::ComputePipeline& ranges_;
  const engine::ComputePipeline& rasterize_;
  mutable engine::Scan::Scratch scan_scratch_;
  mutable engine::RadixSort::Scratch depth_sort_scratch_;
  uint32_t tile_sort_capacity_ = 0;
  engine::RadixSort::Scratch tile_sort_scratch_;
  SplatFrame frame_;
};

}  // namespace e2egs::host
