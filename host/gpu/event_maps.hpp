#pragma once
// Event maps on the GPU: events resident on the device, many windows accumulated in one batch.
// E = C+ * n+ - C- * n- per pixel, plus the per-polarity counts n+ and n-.

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "host/events/event_stream.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

struct IndexWindow {
  uint32_t begin = 0;  // first event index
  uint32_t end = 0;    // one past the last
};

struct Contrast {
  float positive = 0.1f;
  float negative = 0.1f;
};

// Events packed for the kernels (x | y << 16 | positive << 31).
std::vector<uint32_t> pack_events(const EventStream& events);

class DeviceEvents {
 public:
  DeviceEvents(const engine::Context& context, const EventStream& events);
  const engine::Buffer& packed() const noexcept { return packed_; }
  uint32_t count() const noexcept { return count_; }
  SensorSize sensor() const noexcept { return sensor_; }

 private:
  engine::Buffer packed_;
  uint32_t count_ = 0;
  SensorSize sensor_;
};

// How many copies of the count planes a device wants (see accumulate_shared.h): one per CPU
// thread on CPU devices, one on GPUs; fewer when the planes would not fit one storage buffer.
uint32_t default_count_replicas(const engine::DeviceInfo& device, SensorSize sensor, uint32_t windows);

// Output of one accumulation batch, reusable across batches of up to `capacity` windows.
struct EventMapBuffers {
  // replicas = 0: default_count_replicas.
  EventMapBuffers(const engine::Context& context, SensorSize sensor, uint32_t capacity, uint32_t replicas = 0);
  SensorSize sensor;
  uint32_t capacity;
  uint32_t replicas;
  engine::Buffer windows;  // EventWindow[capacity]
  engine::Buffer counts;   // uint[replicas][capacity][2][height][width]; replica 0 holds the result
  engine::Buffer maps;     // float[capacity][height][width]
  size_t pixels() const noexcept { return size_t{sensor.width} * sensor.height; }
};

class EventMapAccumulator {
 public:
  explicit EventMapAccumulator(engine::PipelineCache& cache);

  // Records zeroing, counting and finalising of every window; the caller adds a barrier before
  // reading `out`. Windows must lie inside the stream.
  void record(engine::CommandBatch& batch, const DeviceEvents& events, std::span<const IndexWindow> windows,
              Contrast contrast, EventMapBuffers& out) const;

 private:
  const engine::ComputePipeline& count_;
  const engine::ComputePipeline& finalize_;
};

// Host copies of an accumulation's results.
struct EventMaps {
  SensorSize sensor;
  uint32_t window_count = 0;
  std::vector<float> maps;        // [window][pixel]
  std::vector<uint32_t> counts;   // [window][polarity: 0 positive, 1 negative][pixel]
};

// Convenience for tools and tests: upload-free accumulation of `windows` in one submit, read back.
EventMaps accumulate_event_maps(const engine::Context& context, engine::PipelineCache& cache,
                                const DeviceEvents& events, std::span<const IndexWindow> windows,
                                Contrast contrast, engine::Profiler* profiler = nullptr);

}  // namespace e2egs::host
