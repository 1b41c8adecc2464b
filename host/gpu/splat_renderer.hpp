#pragma once
// The forward Gaussian-splatting renderer on the GPU (shaders/splat/, conventions in
// splat_shared.h). One render = two submits: the first projects, depth-sorts and counts tile
// intersections; the host reads the total to size the intersection lists; the second emits,
// tile-sorts and rasterises.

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
};

// Host copies of one render.
struct SplatImages {
  uint32_t width = 0, height = 0;
  std::vector<float> intensity, alpha, depth, transmittance;
  std::vector<uint32_t> last_entry;  // one past the last list entry each pixel used
};

class SplatRenderer {
 public:
  SplatRenderer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
                uint32_t max_gaussians);

  // Renders `count` GaussianParams from `gaussians` seen from world-to-camera pose T_cw.
  void render(const engine::Buffer& gaussians, uint32_t count, const Eigen::Isometry3d& T_cw, float background,
              engine::Profiler* profiler = nullptr);

  SplatImages download_images() const;
  std::vector<shared::ProjectedGaussian> download_projected(uint32_t count) const;
  uint32_t intersection_count() const noexcept { return intersections_; }

  const engine::Buffer& projected() const noexcept { return projected_; }
  const engine::Buffer& image() const noexcept { return image_; }

 private:
  shared::SplatCameraPush push(const Eigen::Isometry3d& T_cw, uint32_t count, float background) const;
  void reserve_intersections(uint32_t count);

  const engine::Context& context_;
  PinholeCamera camera_;
  uint32_t max_gaussians_;
  uint32_t tiles_x_, tiles_y_;
  engine::Scan scan_;
  engine::RadixSort sort_;
  const engine::ComputePipeline& project_;
  const engine::ComputePipeline& gather_;
  const engine::ComputePipeline& emit_;
  const engine::ComputePipeline& ranges_;
  const engine::ComputePipeline& rasterize_;
  engine::Buffer projected_, depth_keys_, depth_order_, counts_, offsets_, ranges_buffer_, image_, total_;
  engine::Scan::Scratch scan_scratch_;
  engine::RadixSort::Scratch depth_sort_scratch_;
  uint32_t intersection_capacity_ = 0;
  engine::Buffer tile_keys_, gaussian_ids_;
  engine::RadixSort::Scratch tile_sort_scratch_;
  uint32_t intersections_ = 0;
};

}  // namespace e2egs::host
