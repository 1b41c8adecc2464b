#pragma once
// The event simulator: renders the scene along its camera path on the GPU at adaptive time steps
// (nothing in the image moves by more than render.max_pixel_motion pixels between samples, within
// [render.min_step, render.max_step]; see shaders/sim/sim_shared.h for why image motion) and
// turns each step into ESIM-style events. Deterministic for a seed.

#include "engine/buffer.hpp"
#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/primitives/reduce.hpp"
#include "host/events/event_stream.hpp"
#include "host/gpu/sim_kernels.hpp"
#include "host/sim/camera_path.hpp"
#include "host/sim/scene.hpp"

#include <array>
#include <chrono>
#include <functional>
#include <vector>

namespace e2egs::host::sim {

struct Frame {
  std::vector<float> intensity;  // [0, 1], row-major
  std::vector<float> depth;      // z-depth in metres, 0 where nothing was hit
};

struct SimulationStats {
  uint64_t steps = 0;           // accepted samples
  double max_pixel_motion = 0;  // largest image motion predicted for a step, pixels
  double wall_seconds = 0;
};

class Simulator {
 public:
  Simulator(const engine::Context& context, engine::PipelineCache& cache, const Scene& scene);

  Frame render(double t);
  // Records the render of time t into the simulator's own intensity/depth buffers (benchmarks).
  void record_render(engine::CommandBatch& batch, double t) const;
  Eigen::Isometry3d pose_at(double t) const { return path_.pose_at(t); }
  const Scene& scene() const { return scene_; }

  // Simulates [0, duration]; `progress(t, events so far)` is called after a step at most every
  // `report_every` and may return false to stop early (the stream then ends at that step).
  EventStream run(SimulationStats* stats = nullptr,
                  const std::function<bool(double t, uint64_t events)>& progress = {},
                  std::chrono::milliseconds report_every = std::chrono::milliseconds(200));

  // Per-pixel thresholds the run draws (from the scene seed), row-major.
  const std::vector<float>& contrast_positive() const { return contrast_positive_; }
  const std::vector<float>& contrast_negative() const { return contrast_negative_; }

 private:
  shared::RenderPush render_push(double t) const;
  shared::FlowPush flow_push(double t, double probe) const;
  shared::EventsPush events_push(uint32_t step, double t_previous, double dt, uint64_t global_step,
                                 bool initialize) const;

  const engine::Context& context_;
  Scene scene_;
  CameraPath path_;
  SimKernels kernels_;
  engine::Reduce reduce_;
  std::array<uint32_t, 3> kind_counts_{};  // rooms, boxes, spheres
  uint32_t pixels_;
  uint32_t capacity_;
  std::vector<float> contrast_positive_, contrast_negative_;
  engine::Buffer primitives_, intensity_, depth_, log_previous_, motion_, states_, events_, counter_, max_motion_;
  engine::Reduce::Scratch reduce_scratch_;
};

}  // namespace e2egs::host::sim
