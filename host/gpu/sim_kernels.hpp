#pragma once
// Typed wrappers of the simulator's kernels (shaders/sim/).

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "shaders/sim/sim_shared.h"

namespace e2egs::host {

class SimKernels {
 public:
  explicit SimKernels(engine::PipelineCache& cache);

  void render(engine::CommandBatch& batch, const engine::Buffer& primitives, const shared::RenderPush& push,
              const engine::Buffer& intensity, const engine::Buffer& depth) const;
  void reprojection_flow(engine::CommandBatch& batch, const shared::FlowPush& push, const engine::Buffer& depth,
                         const engine::Buffer& motion) const;
  void generate_events(engine::CommandBatch& batch, const shared::EventsPush& push, const engine::Buffer& intensity,
                       const engine::Buffer& log_previous, const engine::Buffer& states, const engine::Buffer& events,
                       const engine::Buffer& counter) const;

 private:
  const engine::ComputePipeline& render_;
  const engine::ComputePipeline& flow_;
  const engine::ComputePipeline& events_;
};

}  // namespace e2egs::host
