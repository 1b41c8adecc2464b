#pragma once
// T consecutive event maps ending at a time: the input of an edge map, shared by `e2egs edges`
// and `e2egs bench edge-quality`.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "host/events/event_stream.hpp"
#include "host/gpu/event_maps.hpp"

#include <vector>

namespace e2egs::tools {

struct WindowMaps {
  std::vector<std::vector<float>> maps;  // E_1..E_T
  std::vector<uint32_t> counts;          // [window][polarity][pixel]
  size_t events = 0;
};

// Splits [t0, t1) into `windows` equal consecutive windows and accumulates them on the GPU.
inline WindowMaps accumulate_windows(const engine::Context& context, engine::PipelineCache& cache,
                                     const host::EventStream& events, const host::DeviceEvents& device_events,
                                     double t0, double t1, uint32_t windows, host::Contrast contrast) {
  std::vector<host::IndexWindow> ranges;
  WindowMaps out;
  for (uint32_t w = 0; w < windows; ++w) {
    const auto [first, last] = events.index_range(t0 + (t1 - t0) * w / windows, t0 + (t1 - t0) * (w + 1) / windows);
    ranges.push_back({static_cast<uint32_t>(first), static_cast<uint32_t>(last)});
    out.events += last - first;
  }
  const host::EventMaps maps = host::accumulate_event_maps(context, cache, device_events, ranges, contrast);
  const size_t pixels = size_t{events.sensor.width} * events.sensor.height;
  for (uint32_t w = 0; w < windows; ++w)
    out.maps.emplace_back(maps.maps.begin() + w * pixels, maps.maps.begin() + (w + 1) * pixels);
  out.counts = maps.counts;
  return out;
}

}  // namespace e2egs::tools
