#include "host/pipeline/event_data.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace e2egs::host::pipeline {

namespace {

EventStream slice(const EventStream& events, size_t first, size_t last) {
  EventStream out;
  out.sensor = events.sensor;
  out.t.assign(events.t.begin() + first, events.t.begin() + last);
  out.x.assign(events.x.begin() + first, events.x.begin() + last);
  out.y.assign(events.y.begin() + first, events.y.begin() + last);
  out.p.assign(events.p.begin() + first, events.p.begin() + last);
  return out;
}

}  // namespace

WindowMaps::WindowMaps(const engine::Context& context, engine::PipelineCache& cache, const EventStream& events,
                       uint32_t capacity, Contrast contrast)
    : context_(context),
      events_(events),
      contrast_(contrast),
      accumulator_(cache),
      buffers_(context, events.sensor, capacity) {}

void WindowMaps::make_resident(double t0, double t1) {
  const auto [first, last] = events_.index_range(t0, t1);
  if (resident_ && first == resident_first_ && last == resident_last_) return;
  resident_.reset();
  if (last > first) resident_ = std::make_unique<DeviceEvents>(context_, slice(events_, first, last));
  resident_first_ = first;
  resident_last_ = last;
}

std::vector<TrainingWindow> WindowMaps::accumulate(std::span<const SampledWindow> windows,
                                                   std::span<const engine::BufferRange> edges,
                                                   engine::Profiler* profiler) {
  if (windows.size() > buffers_.capacity)
    throw std::invalid_argument(fmt::format("{} windows, capacity {}", windows.size(), buffers_.capacity));
  std::vector<IndexWindow> local;
  for (const SampledWindow& w : windows) {
    if (!resident_ || w.events.begin < resident_first_ || w.events.end > resident_last_)
      throw std::logic_error("event window outside the resident span");
    local.push_back({static_cast<uint32_t>(w.events.begin - resident_first_),
                     static_cast<uint32_t>(w.events.end - resident_first_)});
  }
  engine::CommandBatch batch(context_, profiler);
  accumulator_.record(batch, *resident_, local, contrast_, buffers_);
  batch.barrier();
  batch.submit_and_wait();
  std::vector<TrainingWindow> out;
  const VkDeviceSize bytes = buffers_.pixels() * sizeof(float);
  for (size_t k = 0; k < windows.size(); ++k)
    out.push_back({engine::BufferRange(buffers_.maps, k * bytes, bytes), edges[k], windows[k].t0, windows[k].t1});
  return out;
}

std::vector<float> WindowMaps::download_map(uint32_t k) const {
  return engine::download<float>(context_, buffers_.maps, buffers_.pixels(), VkDeviceSize{k} * buffers_.pixels() * 4);
}

ChunkEdgeMaps::ChunkEdgeMaps(const engine::Context& context, engine::PipelineCache& cache, const EventStream& events,
                             const EdgeMapParams& params, Contrast contrast)
    : context_(context),
      events_(events),
      params_(params),
      contrast_(contrast),
      accumulator_(cache),
      kernels_(cache),
      buffers_(context, events.sensor, params) {}

const ChunkEdgeMaps::Entry& ChunkEdgeMaps::get(size_t index, double t0, double t1, engine::Profiler* profiler) {
  auto it = entries_.find(index);
  if (it != entries_.end() && it->second.device) return it->second;
  Entry& entry = entries_[index];
  const SensorSize size = events_.sensor;
  if (entry.map.pixels() == 0) {
    entry.map = ScalarMap(size.width, size.height, 0.0);
    const auto [first, last] = events_.index_range(t0, t1);
    if (last - first < 2) {
      entry.problem = "no events";
    } else {
      DeviceEvents device(context_, slice(events_, first, last));
      std::vector<IndexWindow> slices;
      const uint32_t T = params_.windows;
      for (uint32_t k = 0; k < T; ++k) {
        const double a = t0 + (t1 - t0) * k / T, b = t0 + (t1 - t0) * (k + 1) / T;
        const auto [s0, s1] = events_.index_range(a, b);
        slices.push_back({static_cast<uint32_t>(s0 - first), static_cast<uint32_t>(s1 - first)});
      }
      EventMapBuffers maps(context_, size, T);
      engine::CommandBatch batch(context_, profiler);
      accumulator_.record(batch, device, slices, contrast_, maps);
      batch.barrier();
      batch.submit_and_wait();
      try {
        const EdgeMapResult result =
            kernels_.compute(engine::BufferRange(maps.maps, 0, VkDeviceSize{T} * maps.pixels() * 4), buffers_,
                             profiler);
        entry.map = result.map;
        entry.valid = result.edge_patches > 0;
        if (!entry.valid) entry.problem = "no edge patch";
      } catch (const std::invalid_argument& e) {
        entry.problem = e.what();
      }
    }
  }
  std::vector<float> values(entry.map.values.begin(), entry.map.values.end());
  entry.device = engine::device_buffer<float>(context_, values.size(), fmt::format("edge map chunk {}", index));
  engine::upload(context_, entry.device, values);
  return entry;
}

void ChunkEdgeMaps::keep_only(size_t first, size_t last) {
  for (auto& [index, entry] : entries_)
    if (index < first || index > last) entry.device = engine::Buffer();
}

}  // namespace e2egs::host::pipeline
