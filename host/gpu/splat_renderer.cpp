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

std::array<engine::SpecConstant, 1> tile_constant(const TileGrid& tiles) {
  return {engine::SpecConstant{SPLAT_TILE_CONSTANT_ID, tiles.size}};
}
}  // namespace

uint32_t splat_tile_size(const engine::Context& context, uint32_t requested) {
  if (requested == 0) return context.info().type == VK_PHYSICAL_DEVICE_TYPE_CPU ? 8u : 16u;
  if (!shared::splat_tile_size_supported(requested))
    throw engine::EngineError(fmt::format("splat renderer: tiles of {} px (8 or 16)", requested));
  return requested;
}

SplatFrame::SplatFrame(const engine::Context& context, const PinholeCamera& camera, uint32_t max_gaussians,
                       const TileGrid& tiles)
    : context_(&context),
      capacity_(max_gaussians),
      tiles_(tiles),
      plane_stride_(camera.plane_stride()),
      projected_(engine::device_buffer<shared::ProjectedGaussian>(context, max_gaussians, "splat projected")),
      depth_keys_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat depth keys")),
      depth_order_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat depth order")),
      counts_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat tile counts")),
      offsets_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat tile offsets")),
      entry_begin_(engine::device_buffer<uint32_t>(context, max_gaussians, "splat entry begin")),
      ranges_(engine::device_buffer<shared::TileRange>(context, tiles.count(), "splat tile ranges")),
      image_(engine::device_buffer<float>(context, SPLAT_IMAGE_PLANES * camera.plane_stride(), "splat image")),
      total_(context, 2 * sizeof(uint32_t), engine::MemoryUsage::Readback, "splat intersection total") {
  if (camera.width == 0 || camera.height == 0) throw engine::EngineError("splat renderer: empty image");
  if (tiles.size == 0 || tiles.x != (camera.width + tiles.size - 1) / tiles.size ||
      tiles.y != (camera.height + tiles.size - 1) / tiles.size)
    throw engine::EngineError("splat frame: the tile grid does not cover the image");
  reserve_intersections(std::max<uint32_t>(1u << 16, max_gaussians * 4));
}

void SplatFrame::reserve_intersections(uint32_t count) {
  if (count <= intersection_capacity_) return;
  const uint32_t capacity = std::max(count, intersection_capacity_ + intersection_capacity_ / 2);
  tile_keys_ = engine::device_buffer<uint32_t>(*context_, capacity, "splat tile keys");
  entry_ids_ = engine::device_buffer<uint32_t>(*context_, capacity, "splat entry ids");
  entry_gaussians_ = engine::device_buffer<uint32_t>(*context_, capacity, "splat entry gaussians");
  intersection_capacity_ = capacity;
}

BufferRange SplatFrame::intensity_plane() const {
  const VkDeviceSize plane = plane_stride_ * sizeof(float);
  return BufferRange(image_, SPLAT_IMAGE_INTENSITY * plane, plane);
}

BufferRange SplatFrame::alpha_plane() const {
  const VkDeviceSize plane = plane_stride_ * sizeof(float);
  return BufferRange(image_, SPLAT_IMAGE_ALPHA * plane, plane);
}

SplatRenderer::SplatRenderer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
                             uint32_t max_gaussians, uint32_t tile_size)
    : context_(context),
      camera_(camera),
      max_gaussians_(max_gaussians),
      tiles_(splat_tile_size(context, tile_size), camera.width, camera.height),
      scan_(cache),
      sort_(cache),
      project_(cache.get({"splat/project", 4, sizeof(shared::SplatCameraPush)}, tile_constant(tiles_))),
      gather_(cache.get({"splat/gather_tile_counts", 3, sizeof(shared::SplatCameraPush)})),
      emit_(cache.get({"splat/emit_intersections", 7, sizeof(shared::SplatCameraPush)}, tile_constant(tiles_))),
      ranges_(cache.get({"splat/tile_ranges", 2, sizeof(shared::SplatCameraPush)})),
      rasterize_(cache.get({"splat/rasterize", 5, sizeof(shared::SplatCameraPush)}, tile_constant(tiles_))),
      scan_scratch_(context, max_gaussians),
      depth_sort_scratch_(context, max_gaussians),
      frame_(context, camera, max_gaussians, tiles_) {}

shared::SplatCameraPush SplatRenderer::push(const Eigen::Isometry3d& T_cw, uint32_t count, float background) const {
  shared::SplatCameraPush p{};
  write_rigid_transform(p, T_cw);
  write_pinhole(p, camera_.fx, camera_.fy, camera_.cx, camera_.cy);
  p.width = camera_.width;
  p.height = camera_.height;
  p.tiles_x = tiles_.x;
  p.tiles_y = tiles_.y;
  p.gaussian_count = count;
  p.background = background;
  p.image_plane_stride = static_cast<uint32_t>(camera_.plane_stride());
  return p;
}

void SplatRenderer::record_project(engine::CommandBatch& batch, SplatFrame& frame, const engine::Buffer& gaussians,
                                   uint32_t count, const Eigen::Isometry3d& T_cw, float background) const {
  if (count > max_gaussians_ || count > frame.capacity_)
    throw engine::EngineError(fmt::format("splat renderer: {} Gaussians, capacity {} (frame {})", count, max_gaussians_,
                                          frame.capacity_));
  if (frame.tiles_.size != tiles_.size || frame.tiles_.count() != tiles_.count())
    throw engine::EngineError(fmt::format("splat renderer: a frame of {}x{} tiles of {} px, the renderer's are {}x{} of {}",
                                          frame.tiles_.x, frame.tiles_.y, frame.tiles_.size, tiles_.x, tiles_.y,
                                          tiles_.size));
  frame.gaussian_count_ = count;
  frame.T_cw_ = T_cw;
  frame.push_ = push(T_cw, count, background);
  if (count == 0) return;
  const shared::SplatCameraPush& p = frame.push_;
  const engine::Groups per_gaussian = engine::linear_groups(context_.info(), count, SPLAT_WORKGROUP_SIZE);
  {
    engine::PassScope pass(batch, "splat project");
    batch.dispatch(project_,
                   {BufferRange(gaussians), BufferRange(frame.projected_), BufferRange(frame.depth_keys_),
                    BufferRange(frame.depth_order_)},
                   p, per_gaussian);
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "splat depth sort");
    sort_.record(batch, frame.depth_keys_, frame.depth_order_, count, 32, depth_sort_scratch_);
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "splat count + scan");
    batch.dispatch(gather_, {BufferRange(frame.projected_), BufferRange(frame.depth_order_), BufferRange(frame.counts_)},
                   p, per_gaussian);
    batch.barrier();
    scan_.record(batch, frame.counts_, frame.offsets_, count, scan_scratch_);
    batch.barrier();
    const VkDeviceSize last = VkDeviceSize{count - 1} * sizeof(uint32_t);
    batch.copy(BufferRange(frame.offsets_, last, 4), BufferRange(frame.total_, 0, 4));
    batch.copy(BufferRange(frame.counts_, last, 4), BufferRange(frame.total_, 4, 4));
    batch.barrier();
  }
}

void SplatRenderer::finish_project(SplatFrame& frame) {
  if (frame.gaussian_count_ == 0) {
    frame.intersections_ = 0;
    return;
  }
  frame.total_.invalidate_mapped();
  uint32_t words[2];
  std::memcpy(words, frame.total_.mapped(), sizeof words);
  frame.intersections_ = words[0] + words[1];
  frame.reserve_intersections(frame.intersections_);
  if (frame.intersections_ > tile_sort_capacity_) {
    tile_sort_capacity_ = std::max(frame.intersections_, tile_sort_capacity_ + tile_sort_capacity_ / 2);
    tile_sort_scratch_ = engine::RadixSort::Scratch(context_, tile_sort_capacity_);
  }
}

void SplatRenderer::record_rasterize(engine::CommandBatch& batch, SplatFrame& frame) {
  const shared::SplatCameraPush& p = frame.push_;
  batch.fill(BufferRange(frame.ranges_), 0);
  batch.barrier();
  if (frame.intersections_ > 0) {
    engine::PassScope pass(batch, "splat emit + tile sort");
    const engine::Groups per_gaussian = engine::linear_groups(context_.info(), frame.gaussian_count_, SPLAT_WORKGROUP_SIZE);
    batch.dispatch(emit_,
                   {BufferRange(frame.projected_), BufferRange(frame.depth_order_), BufferRange(frame.offsets_),
                    BufferRange(frame.tile_keys_), BufferRange(frame.entry_ids_), BufferRange(frame.entry_gaussians_),
                    BufferRange(frame.entry_begin_)},
                   p, per_gaussian);
    batch.barrier();
    sort_.record(batch, frame.tile_keys_, frame.entry_ids_, frame.intersections_,
                 bits_for(tiles_.count()), tile_sort_scratch_);
    batch.barrier();
    shared::SplatCameraPush ranges_push = p;
    ranges_push.gaussian_count = frame.intersections_;
    batch.dispatch(ranges_, {BufferRange(frame.tile_keys_), BufferRange(frame.ranges_)}, ranges_push,
                   engine::linear_groups(context_.info(), frame.intersections_, SPLAT_WORKGROUP_SIZE));
    batch.barrier();
  }
  {
    engine::PassScope pass(batch, "splat rasterize");
    batch.dispatch(rasterize_,
                   {BufferRange(frame.projected_), BufferRange(frame.ranges_), BufferRange(frame.entry_ids_),
                    BufferRange(frame.entry_gaussians_), BufferRange(frame.image_)},
                   p, engine::Groups{tiles_.x, tiles_.y, 1});
    batch.barrier();
  }
}

void SplatRenderer::render(SplatFrame& frame, const engine::Buffer& gaussians, uint32_t count,
                           const Eigen::Isometry3d& T_cw, float background, engine::Profiler* profiler) {
  engine::CommandBatch batch(context_, profiler);
  record_project(batch, frame, gaussians, count, T_cw, background);
  if (count > 0) batch.submit_and_wait();
  finish_project(frame);
  record_rasterize(batch, frame);
  batch.submit_and_wait();
}

SplatImages SplatRenderer::download_images(const SplatFrame& frame) const {
  const size_t pixels = camera_.pixels(), stride = camera_.plane_stride();
  const std::vector<float> all = engine::download<float>(context_, frame.image(), SPLAT_IMAGE_PLANES * stride);
  auto plane = [&](size_t k) {
    return std::vector<float>(all.begin() + k * stride, all.begin() + k * stride + pixels);
  };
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

std::vector<shared::ProjectedGaussian> SplatRenderer::download_projected(const SplatFrame& frame, uint32_t count) const {
  return engine::download<shared::ProjectedGaussian>(context_, frame.projected(), count);
}

std::vector<float> expected_depth(const SplatImages& images) {
  std::vector<float> depth(images.depth.size(), 0.0f);
  for (size_t i = 0; i < depth.size(); ++i)
    if (images.alpha[i] > 0) depth[i] = images.depth[i] / images.alpha[i];
  return depth;
}

}  // namespace e2egs::host
