#include "host/gpu/sim_kernels.hpp"

namespace e2egs::host {

using engine::BufferRange;

SimKernels::SimKernels(engine::PipelineCache& cache)
    : render_(cache.get({"sim/render_scene", 3, sizeof(shared::RenderPush)})),
      flow_(cache.get({"sim/reprojection_flow", 2, sizeof(shared::FlowPush)})),
      events_(cache.get({"sim/generate_events", 5, sizeof(shared::EventsPush)})) {}

void SimKernels::render(engine::CommandBatch& batch, const engine::Buffer& primitives, const shared::RenderPush& push,
                        const engine::Buffer& intensity, const engine::Buffer& depth) const {
  const engine::Groups groups{(push.width + SIM_TILE - 1) / SIM_TILE, (push.height + SIM_TILE - 1) / SIM_TILE, 1};
  batch.dispatch(render_, {BufferRange(primitives), BufferRange(intensity), BufferRange(depth)}, push, groups);
}

void SimKernels::reprojection_flow(engine::CommandBatch& batch, const shared::FlowPush& push,
                                   const engine::Buffer& depth, const engine::Buffer& motion) const {
  const engine::Groups groups{(push.width + SIM_TILE - 1) / SIM_TILE, (push.height + SIM_TILE - 1) / SIM_TILE, 1};
  batch.dispatch(flow_, {BufferRange(depth), BufferRange(motion)}, push, groups);
}

void SimKernels::generate_events(engine::CommandBatch& batch, const shared::EventsPush& push,
                                 const engine::Buffer& intensity, const engine::Buffer& log_previous,
                                 const engine::Buffer& states, const engine::Buffer& events,
                                 const engine::Buffer& counter) const {
  batch.dispatch(events_,
                 {BufferRange(intensity), BufferRange(log_previous), BufferRange(states), BufferRange(events),
                  BufferRange(counter)},
                 push, engine::linear_groups(batch.context().info(), push.pixels, SIM_PIXEL_WORKGROUP_SIZE));
}

}  // namespace e2egs::host
