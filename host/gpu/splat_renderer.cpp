#include "host/gpu/splat_renderer.hpp"

#include "engine/error.hpp"
#include "host/gpu/push_constants.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstring>

namespace e2egs::host {

using engine::BufferRange;

namespace {
uint32_t bits_for(uint32_t values) { return std::max(1u, static_cast<uint32_t>(std::bit_width(values - 1u))); }
}  // namespace

SplatRenderer::SplatRenderer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
                             uint32_t max_gaussians)
    : context_(context),
      camera_(camera),
      max_gaussians_(max_gaussians),
      tiles_x_((camera.width + SPLAT_TILE - 1) / SPLAT_TILE),
      tiles_y_((camera.height + SPLAT_TILE - 1) / SPLAT_TILE),
      scan_(cache),
      sort_(cache),
      project_(cache.get({"splat/project", 4, sizeof(shared::SplatCameraPush)})),
      gather_(cache.get({"splat/gather_tile_counts", 3, sizeof(shared::SplatCameraPush)})),
      emit_(cache.get({"splat/emit_intersections", 5, sizeof(shared::SplatCameraPush)})),
      ranges_(cache.get({"splat/tile_ranges", 2, sizeof(shared::SplatCameraPush)})),
      rasterize_(cache.get({"splat/rasterize", 4, sizeof(shared::SplatCameraPush)})),
      projected_(engine::device_buffer<shared::ProjectedGaussian>(context, max_gaussians, "splat projected")),
      depth_keys_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat depth keys")),
      depth_order_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat depth order")),
      counts_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat tile counts")),
      offsets_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat tile offsets")),
      ranges_buffer_(engine::device_buffer<shared::TileRange>(context, size_t{tiles_x_} * tiles_y_, "splat tile ranges")),
      image_(engine::device_buffer<float>(context, size_t{SPLAT_IMAGE_PLANES} * camera.width * camera.height,
                                          "splat image")),
      total_(context, 2 * sizeof(uint32_t), engine::MemoryUsage::Readback, "splat intersection total"),
      scan_scratch_(context, max_gaussians),
      depth_sort_scratch_(context, max_gaussians) {
  if (camera.width == 0 || camera.height == 0) throw engine::EngineError("splat renderer: empty image");
  reserve_intersections(std::max<uint32_t>(1u << 16, max_gaussians * 4));
}

void SplatRenderer::reserve_intersections(uint32_t count) {
  if (count <= intersection_capacity_) return;
  const uint32_t capacity = std::max(count, intersection_capacity_ + intersection_capacity_ / 2);
  tile_keys_ = engine::device_buffer<uint32_t>(context_, capacity, "splat tile keys");
  gaussian_ids_ = engine::device_buffer<uint32_t>(context_, capacity, "splat gaussian ids");
  tile_sort_scratch_ = engine::RadixSort::Scratch(context_, capacity);
  intersection_capacity_ = capacity;
}

shared::SplatCameraPush SplatRenderer::push(const Eigen::Isometry3d& T_cw, uint32_t count, float background) const {
  shared::SplatCameraPush p{};
  write_rigid_transform(p, T_cw);
  write_pinhole(p, camera_.fx, camera_.fy, camera_.cx, camera_.cy);
  p.width = camera_.width;
  p.height = camera_.height;
  p.tiles_x = tiles_x_;
  p.tiles_y = tiles_y_;
  p.gaussian_count = count;
  p.background = background;
  return p;
}

void SplatRenderer::render(const engine::Buffer& gaussians, uint32_t count, const Eigen::Isometry3d& T_cw,
                           float background, engine::Profiler* profiler) {
  if (count > max_gaussians_)
    throw engine::EngineError(fmt::format("splat renderer: {} Gaussians, capacity {}", count, max_gaussians_));
  const engine::DeviceInfo& device = context_.info();
  const shared::SplatCameraPush p = push(T_cw, count, background);
  const engine::Groups per_gaussian = engine::linear_groups(device, count, SPLAT_WORKGROUP_SIZE);

  engine::CommandBatch batch(context_, profiler);
  if (count > 0) {
    {
      engine::PassScope pass(batch, "splat project");
      batch.dispatch(project_, {BufferRange(gaussians), BufferRange(projected_), BufferRange(depth_keys_), BufferRange(depth_order_)},
                     p, per_gaussian);
      batch.barrier();
    }
    {
      engine::PassScope pass(batch, "splat depth sort");
      sort_.record(batch, depth_keys_, depth_order_, count, 32, depth_sort_scratch_);
      batch.barrier();
    }
    {
      engine::PassScope pass(batch, "splat count + scan");
      batch.dispatch(gather_, {BufferRange(projected_), BufferRange(depth_order_), BufferRange(counts_)}, p, per_gaussian);
      batch.barrier();
      scan_.record(batch, counts_, offsets_, count, scan_scratch_);
      batch.barrier();
      const VkDeviceSize last = VkDeviceSize{count - 1} * sizeof(uint32_t);
      batch.copy(BufferRange(offsets_, last, 4), BufferRange(total_, 0, 4));
      batch.copy(BufferRange(counts_, last, 4), BufferRange(total_, 4, 4));
    }
    batch.submit_and_wait();
    total_.invalidate_mapped();
    uint32_t words[2];
    std::memcpy(words, total_.mapped(), sizeof words);
    intersections_ = words[0] + words[1];
  } else {
    intersections_ = 0;
  }
  reserve_intersections(intersections_);

  batch.fill(BufferRange(ranges_buffer_), 0);
  batch.barrier();
  if (intersections_ > 0) {
    engine::PassScope pass(batch, "splat emit + tile sort");
    batch.dispatch(emit_,
                   {BufferRange(projected_), BufferRange(depth_order_), BufferRange(offsets_), BufferRange(tile_keys_),
                    BufferRange(gaussian_ids_)},
                   p, per_gaussian);
    batch.barrier();
    sort_.record(batch, tile_keys_, gaussian_ids_, intersections_, bits_for(tiles_x_ * tiles_y_), tile_sort_scratch_);
    batch.barrier();
    shared::SplatCameraPush ranges_push = p;
    ranges_push.gaussian_count = intersections_;
    batch.dispatch(ranges_, {BufferRange(tile_keys_), BufferRange(ranges_buffer_)}, ranges_push,
                   engine::linear_groups(device, intersections_, SPLAT_WORKGROUP_SIZE));
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "splat rasterize");
    batch.dispatch(rasterize_,
                   {BufferRange(projected_), BufferRange(ranges_buffer_), BufferRange(gaussian_ids_), BufferRange(image_)}, p,
                   engine::Groups{tiles_x_, tiles_y_, 1});
  }
  batch.submit_and_wait();
}

SplatImages SplatRenderer::download_images() const {
  const size_t pixels = size_t{camera_.width} * camera_.height;
  const std::vector<float> all = engine::download<float>(context_, image_, SPLAT_IMAGE_PLANES * pixels);
  auto plane = [&](size_t k) { return std::vector<float>(all.begin() + k * pixels, all.begin() + (k + 1) * pixels); };
  SplatImages out;
  out.width = camera_.width;
  out.height = camera_.height;
  out.intensity = plane(SPLAT_IMAGE_INTENSITY);
  out.alpha = plane(SPLAT_IMAGE_ALPHA);
  out.depth = plane(SPLAT_IMAGE_DEPTH);
  out.transmittance = plane(SPLAT_IMAGE_TRANSMITTANCE);
  for (float f : plane(SPLAT_IMAGE_LAST)) out.last_entry.push_back(std::bit_cast<uint32_t>(f));
  return out;
}

std::vector<shared::ProjectedGaussian> SplatRenderer::download_projected(uint32_t count) const {
  return engine::download<shared::ProjectedGaussian>(context_, projected_, count);
}

}  // namespace e2egs::host
