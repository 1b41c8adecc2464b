#pragma once
// The event data a reconstruction trains on, on the device: the events of the span of chunks a
// stage works on (uploaded once per stage, so streams larger than one storage buffer still run),
// the event maps of each iteration's windows, and one edge map per chunk.

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "host/edges/edge_map.hpp"
#include "host/events/event_stream.hpp"
#include "host/gpu/edge_maps.hpp"
#include "host/gpu/event_maps.hpp"
#include "host/pipeline/chunking.hpp"
#include "host/train/splat_trainer.hpp"

#include <map>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace e2egs::host::pipeline {

class WindowMaps {
 public:
  WindowMaps(const engine::Context& context, engine::PipelineCache& cache, const EventStream& events,
             uint32_t capacity, Contrast contrast);

  // Makes the events with t0 <= t < t1 resident; a no-op when they already are.
  void make_resident(double t0, double t1);
  // Accumulates the maps of `windows` (indices into the whole stream, inside the resident span)
  // in one submit; the returned TrainingWindows point at them, with edges[k] as their edge maps.
  std::vector<TrainingWindow> accumulate(std::span<const SampledWindow> windows,
                                         std::span<const engine::BufferRange> edges,
                                         engine::Profiler* profiler = nullptr);
  // The map of window k of the last accumulate (width * height floats).
  std::vector<float> download_map(uint32_t k) const;

 private:
  const engine::Context& context_;
  const EventStream& events_;
  Contrast contrast_;
  EventMapAccumulator accumulator_;
  EventMapBuffers buffers_;
  std::unique_ptr<DeviceEvents> resident_;
  size_t resident_first_ = 0, resident_last_ = 0;
};

// Edge maps per chunk, computed on first use from `windows` equal time slices of the chunk's
// events; device copies are kept for the chunks of the current stage only.
class ChunkEdgeMaps {
 public:
  ChunkEdgeMaps(const engine::Context& context, engine::PipelineCache& cache, const EventStream& events,
                const EdgeMapParams& params, Contrast contrast);

  struct Entry {
    ScalarMap map;       // M in [0, 1]; all zero when the chunk's events gave no edge map
    bool valid = false;  // false: too few events or no temporal change (M is zero)
    std::string problem;  // why, when not valid
    engine::Buffer device;
  };
  // The edge map of [t0, t1) for chunk `index` (computed once).
  const Entry& get(size_t index, double t0, double t1, engine::Profiler* profiler = nullptr);
  // Frees device copies of chunks outside [first, last].
  void keep_only(size_t first, size_t last);

 private:
  const engine::Context& context_;
  const EventStream& events_;
  EdgeMapParams params_;
  Contrast contrast_;
  EventMapAccumulator accumulator_;
  EdgeMapKernels kernels_;
  EdgeMapBuffers buffers_;
  std::map<size_t, Entry> entries_;
};

}  // namespace e2egs::host::pipeline
