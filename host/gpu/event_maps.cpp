#include "host/gpu/event_maps.hpp"

#include "shaders/events/accumulate_shared.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <thread>

namespace e2egs::host {

using engine::BufferRange;

std::vector<uint32_t> pack_events(const EventStream& events) {
  std::vector<uint32_t> packed(events.size());
  for (size_t i = 0; i < events.size(); ++i)
    packed[i] = uint32_t{events.x[i]} | (uint32_t{events.y[i]} << EVENT_Y_SHIFT) |
                (events.p[i] > 0 ? EVENT_POLARITY_BIT : 0u);
  return packed;
}

DeviceEvents::DeviceEvents(const engine::Context& context, const EventStream& events)
    : packed_(engine::device_buffer<uint32_t>(context, events.size(), "events packed")),
      count_(static_cast<uint32_t>(events.size())),
      sensor_(events.sensor) {
  if (events.size() > UINT32_MAX) throw std::invalid_argument("more than 2^32 events in one device stream");
  if (sensor_.width == 0 || sensor_.height == 0 || sensor_.width > EVENT_MAX_WIDTH || sensor_.height > EVENT_MAX_HEIGHT)
    throw std::invalid_argument(fmt::format("sensor size {}x{} is not supported", sensor_.width, sensor_.height));
  engine::upload(context, packed_, pack_events(events));
}

uint32_t default_count_replicas(const engine::DeviceInfo& device, SensorSize sensor, uint32_t windows) {
  if (device.type != VK_PHYSICAL_DEVICE_TYPE_CPU) return 1;
  const uint64_t plane_bytes = uint64_t{2} * windows * sensor.width * sensor.height * sizeof(uint32_t);
  const uint64_t fit = std::max<uint64_t>(1, device.max_storage_buffer_range / std::max<uint64_t>(1, plane_bytes));
  const uint32_t threads = std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
  return static_cast<uint32_t>(std::min<uint64_t>(threads, fit));
}

EventMapBuffers::EventMapBuffers(const engine::Context& context, SensorSize sensor_size, uint32_t window_capacity,
                                 uint32_t replica_count)
    : sensor(sensor_size),
      capacity(window_capacity),
      replicas(replica_count ? replica_count : default_count_replicas(context.info(), sensor_size, window_capacity)),
      windows(engine::device_buffer<shared::EventWindow>(context, window_capacity, "event windows")),
      counts(engine::device_buffer<uint32_t>(context, size_t{2} * replicas * window_capacity * pixels(),
                                             "event counts")),
      maps(engine::device_buffer<float>(context, size_t{window_capacity} * pixels(), "event maps")) {}

EventMapAccumulator::EventMapAccumulator(engine::PipelineCache& cache)
    : count_(cache.get({"events/accumulate_count", 3, sizeof(shared::AccumulatePush)})),
      finalize_(cache.get({"events/accumulate_finalize", 2, sizeof(shared::FinalizePush)})) {}

void EventMapAccumulator::record(engine::CommandBatch& batch, const DeviceEvents& events,
                                 std::span<const IndexWindow> windows, Contrast contrast,
                                 EventMapBuffers& out) const {
  if (windows.empty()) return;
  if (windows.size() > out.capacity)
    throw std::invalid_argument(fmt::format("{} windows for buffers of {}", windows.size(), out.capacity));
  if (!(out.sensor == events.sensor()))
    throw std::invalid_argument("event map buffers and events disagree on the sensor size");
  std::vector<shared::EventWindow> gpu_windows(windows.size());
  uint32_t longest = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    if (windows[i].begin > windows[i].end || windows[i].end > events.count())
      throw std::invalid_argument(fmt::format("window {} [{}, {}) outside the {} events", i, windows[i].begin,
                                              windows[i].end, events.count()));
    gpu_windows[i] = {windows[i].begin, windows[i].end};
    longest = std::max(longest, windows[i].end - windows[i].begin);
  }
  const uint32_t window_count = static_cast<uint32_t>(windows.size());
  const size_t pixels = out.pixels();
  const engine::DeviceInfo& device = batch.context().info();
  engine::PassScope pass(batch, "accumulate");

  batch.update(BufferRange(out.windows, 0, gpu_windows.size() * sizeof(shared::EventWindow)),
               std::as_bytes(std::span(gpu_windows)));
  // Replica r's planes start at r * replica_stride; only the planes of these windows are used.
  const size_t replica_stride = size_t{2} * window_count * pixels;
  const BufferRange counts(out.counts, 0, out.replicas * replica_stride * sizeof(uint32_t));
  batch.fill(counts, 0);
  batch.barrier();

  const uint32_t groups_per_window = std::max(1u, (longest + ACCUMULATE_EVENTS_PER_GROUP - 1) / ACCUMULATE_EVENTS_PER_GROUP);
  const shared::AccumulatePush push{out.sensor.width, out.sensor.height, window_count, groups_per_window,
                                    out.replicas};
  batch.dispatch(count_, {BufferRange(events.packed()), BufferRange(out.windows), counts}, push,
                 engine::linear_groups(device, uint64_t{groups_per_window} * window_count, 1));
  batch.barrier();

  const shared::FinalizePush finalize{static_cast<uint32_t>(pixels), window_count, out.replicas,
                                      contrast.positive, contrast.negative};
  const BufferRange maps(out.maps, 0, window_count * pixels * sizeof(float));
  batch.dispatch(finalize_, {counts, maps}, finalize,
                 engine::linear_groups(device, window_count * pixels, ACCUMULATE_FINALIZE_WORKGROUP_SIZE));
}

EventMaps accumulate_event_maps(const engine::Context& context, engine::PipelineCache& cache,
                                const DeviceEvents& events, std::span<const IndexWindow> windows,
                                Contrast contrast, engine::Profiler* profiler) {
  EventMapAccumulator accumulator(cache);
  EventMapBuffers buffers(context, events.sensor(), static_cast<uint32_t>(std::max<size_t>(1, windows.size())));
  engine::CommandBatch batch(context, profiler);
  accumulator.record(batch, events, windows, contrast, buffers);
  batch.submit_and_wait();
  EventMaps result;
  result.sensor = events.sensor();
  result.window_count = static_cast<uint32_t>(windows.size());
  result.maps = engine::download<float>(context, buffers.maps, windows.size() * buffers.pixels());
  result.counts = engine::download<uint32_t>(context, buffers.counts, 2 * windows.size() * buffers.pixels());
  return result;
}

}  // namespace e2egs::host
