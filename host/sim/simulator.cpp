#include "host/sim/simulator.hpp"

#include "engine/error.hpp"
#include "host/gpu/push_constants.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>

namespace e2egs::host::sim {
namespace {

uint32_t primitive_kind(PrimitiveKind k) {
  switch (k) {
    case PrimitiveKind::Room: return SIM_PRIMITIVE_ROOM;
    case PrimitiveKind::Box: return SIM_PRIMITIVE_BOX;
    case PrimitiveKind::Sphere: return SIM_PRIMITIVE_SPHERE;
  }
  return SIM_PRIMITIVE_BOX;
}

shared::SimPrimitive to_gpu(const SceneObject& o) {
  constexpr double kDegrees = M_PI / 180.0;
  shared::SimPrimitive p{};
  p.kind = primitive_kind(o.kind);
  p.texture = static_cast<uint32_t>(o.texture);  // TextureKind follows the SIM_TEXTURE_* order
  p.seed = o.seed;
  p.yaw_cos = static_cast<float>(std::cos(o.yaw_degrees * kDegrees));
  p.yaw_sin = static_cast<float>(std::sin(o.yaw_degrees * kDegrees));
  p.center_x = static_cast<float>(o.center.x());
  p.center_y = static_cast<float>(o.center.y());
  p.center_z = static_cast<float>(o.center.z());
  p.radius = static_cast<float>(o.radius);
  p.half_x = static_cast<float>(o.size.x() / 2);
  p.half_y = static_cast<float>(o.size.y() / 2);
  p.half_z = static_cast<float>(o.size.z() / 2);
  p.texture_scale = static_cast<float>(o.texture_scale);
  p.albedo = static_cast<float>(o.albedo);
  p.contrast = static_cast<float>(o.contrast);
  p.texture_cos = static_cast<float>(std::cos(o.texture_angle_degrees * kDegrees));
  p.texture_sin = static_cast<float>(std::sin(o.texture_angle_degrees * kDegrees));
  return p;
}
static_assert(static_cast<uint32_t>(TextureKind::Glyphs) == SIM_TEXTURE_GLYPHS);
static_assert(static_cast<uint32_t>(TextureKind::Step) == SIM_TEXTURE_STEP);

// Events one step can add per pixel: a step moves edges by under a pixel, so a pixel crosses a
// few levels at most (plus one noise event); blocks are flushed with this much room left.
constexpr uint32_t kMarginEventsPerPixel = 8;

}  // namespace

Simulator::Simulator(const engine::Context& context, engine::PipelineCache& cache, const Scene& scene)
    : context_(context),
      scene_(scene),
      path_(scene.keyframes),
      kernels_(cache),
      reduce_(cache),
      pixels_(scene.width * scene.height),
      capacity_(static_cast<uint32_t>(std::min<uint64_t>(std::max<uint64_t>(1u << 20, uint64_t{pixels_} * 4 * kMarginEventsPerPixel),
                                                          context.info().max_storage_buffer_range / sizeof(shared::SimEvent)))),
      reduce_scratch_(context) {
  // Grouped by kind, in scene order within a kind (see RenderPush).
  if (capacity_ < 2 * kMarginEventsPerPixel * pixels_)
    throw engine::EngineError(fmt::format("simulator: {}x{} pixels need more event buffer than the device allows",
                                          scene.width, scene.height));
  std::vector<shared::SimPrimitive> primitives;
  for (PrimitiveKind kind : {PrimitiveKind::Room, PrimitiveKind::Box, PrimitiveKind::Sphere})
    for (const SceneObject& o : scene.objects)
      if (o.kind == kind) {
        primitives.push_back(to_gpu(o));
        ++kind_counts_[static_cast<size_t>(kind)];
      }
  primitives_ = engine::device_buffer<shared::SimPrimitive>(context, primitives.size(), "sim primitives");
  engine::upload(context, primitives_, primitives);
  intensity_ = engine::device_buffer<float>(context, pixels_, "sim intensity");
  depth_ = engine::device_buffer<float>(context, pixels_, "sim depth");
  log_previous_ = engine::device_buffer<float>(context, pixels_, "sim log previous");
  motion_ = engine::device_buffer<float>(context, pixels_, "sim image motion");
  states_ = engine::device_buffer<shared::SimPixelState>(context, pixels_, "sim pixel states");
  events_ = engine::device_buffer<shared::SimEvent>(context, capacity_, "sim events");
  counter_ = engine::device_buffer<uint32_t>(context, 1, "sim event counter");
  max_motion_ = engine::device_buffer<uint32_t>(context, 1, "sim max image motion");

  // Per-pixel thresholds: N(C, sigma) clamped at 0.01, as ESIM and v2e draw them.
  std::mt19937 rng(scene.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  contrast_positive_.resize(pixels_);
  contrast_negative_.resize(pixels_);
  for (uint32_t i = 0; i < pixels_; ++i) {
    const double a = unit(rng), b = unit(rng);
    contrast_positive_[i] = static_cast<float>(std::max(0.01, scene.sensor.contrast_positive + scene.sensor.threshold_sigma * a));
    contrast_negative_[i] = static_cast<float>(std::max(0.01, scene.sensor.contrast_negative + scene.sensor.threshold_sigma * b));
  }
}

shared::RenderPush Simulator::render_push(double t) const {
  shared::RenderPush push{};
  write_rigid_transform(push, path_.pose_at(t));
  write_pinhole(push, scene_.fx, scene_.fy, scene_.cx, scene_.cy);
  push.width = scene_.width;
  push.height = scene_.height;
  push.supersample = scene_.render.supersample;
  push.room_count = kind_counts_[static_cast<size_t>(PrimitiveKind::Room)];
  push.box_count = kind_counts_[static_cast<size_t>(PrimitiveKind::Box)];
  push.sphere_count = kind_counts_[static_cast<size_t>(PrimitiveKind::Sphere)];
  push.light_x = static_cast<float>(scene_.render.light.x());
  push.light_y = static_cast<float>(scene_.render.light.y());
  push.light_z = static_cast<float>(scene_.render.light.z());
  push.ambient = static_cast<float>(scene_.render.ambient);
  return push;
}

shared::FlowPush Simulator::flow_push(double t, double probe) const {
  const Eigen::Isometry3d later_from_earlier = path_.pose_at(t + probe).inverse() * path_.pose_at(t);
  shared::FlowPush push{};
  write_rigid_transform(push, later_from_earlier);
  write_pinhole(push, scene_.fx, scene_.fy, scene_.cx, scene_.cy);
  push.width = scene_.width;
  push.height = scene_.height;
  return push;
}

shared::EventsPush Simulator::events_push(uint32_t step, double t_previous, double dt, uint64_t global_step,
                                          bool initialize) const {
  shared::EventsPush push{};
  push.pixels = pixels_;
  push.log_mode = scene_.sensor.log == LogMode::LinLog ? SIM_LOG_LINLOG : SIM_LOG_PLAIN;
  push.log_eps = static_cast<float>(scene_.sensor.log_eps);
  push.step = step;
  push.t_previous = static_cast<float>(t_previous);
  push.dt = static_cast<float>(dt);
  push.refractory = static_cast<float>(scene_.sensor.refractory);
  push.shot_noise_rate = static_cast<float>(scene_.sensor.shot_noise_rate);
  push.leak_rate = static_cast<float>(scene_.sensor.leak_rate);
  push.seed = scene_.seed;
  push.global_step = static_cast<uint32_t>(global_step);
  push.capacity = capacity_;
  push.initialize = initialize ? 1u : 0u;
  return push;
}

void Simulator::record_render(engine::CommandBatch& batch, double t) const {
  kernels_.render(batch, primitives_, render_push(t), intensity_, depth_);
}

Frame Simulator::render(double t) {
  engine::CommandBatch batch(context_);
  kernels_.render(batch, primitives_, render_push(t), intensity_, depth_);
  batch.submit_and_wait();
  return {engine::download<float>(context_, intensity_, pixels_), engine::download<float>(context_, depth_, pixels_)};
}

EventStream Simulator::run(SimulationStats* stats_out, const std::function<bool(double, uint64_t)>& progress,
                           std::chrono::milliseconds report_every) {
  const auto wall_start = std::chrono::steady_clock::now();
  SimulationStats stats;
  EventStream stream;
  stream.sensor = {scene_.width, scene_.height};

  std::vector<shared::SimPixelState> states(pixels_);
  for (uint32_t i = 0; i < pixels_; ++i)
    states[i] = {0.0f, -1e30f, contrast_positive_[i], contrast_negative_[i]};
  engine::upload(context_, states_, states);

  engine::Buffer probe(context_, 2 * sizeof(uint32_t), engine::MemoryUsage::Readback, "sim probe");
  auto probe_word = [&](size_t i) {
    probe.invalidate_mapped();
    uint32_t v;
    std::memcpy(&v, probe.mapped() + i * sizeof(uint32_t), sizeof v);
    return v;
  };
  // Image speed at the sample just rendered, from its depth and the path over a short probe.
  const double probe_interval = std::max(scene_.render.min_step, 1e-4);
  auto record_speed_probe = [&](engine::CommandBatch& b, double t) {
    b.barrier();
    kernels_.reprojection_flow(b, flow_push(t, probe_interval), depth_, motion_);
    b.barrier();
    reduce_.record(b, engine::ReduceOp::MaxFloat, motion_, pixels_, max_motion_, reduce_scratch_);
    b.barrier();
    b.copy(engine::BufferRange(max_motion_, 0, 4), engine::BufferRange(probe, 0, 4));
    b.copy(engine::BufferRange(counter_, 0, 4), engine::BufferRange(probe, 4, 4));
  };

  engine::CommandBatch batch(context_);
  batch.fill(counter_, 0);
  kernels_.render(batch, primitives_, render_push(0.0), intensity_, depth_);
  batch.barrier();
  kernels_.generate_events(batch, events_push(0, 0, 0, 0, true), intensity_, log_previous_, states_, events_, counter_);
  record_speed_probe(batch, 0.0);
  batch.submit_and_wait();

  const double duration = scene_.duration;
  std::vector<double> step_start, step_length;  // of the steps in the current output block
  uint64_t global_step = 0;
  double t = 0;
  auto last_report = std::chrono::steady_clock::now();

  auto flush = [&](uint32_t count) {
    std::vector<shared::SimEvent> block = engine::download<shared::SimEvent>(context_, events_, count);
    // Atomic appends arrive in any order; (step, fraction, pixel) restores a deterministic one.
    std::sort(block.begin(), block.end(), [](const shared::SimEvent& a, const shared::SimEvent& b) {
      if ((a.step_and_polarity >> 1) != (b.step_and_polarity >> 1)) return (a.step_and_polarity >> 1) < (b.step_and_polarity >> 1);
      if (a.fraction != b.fraction) return a.fraction < b.fraction;
      return a.pixel < b.pixel;
    });
    for (const shared::SimEvent& e : block) {
      const uint32_t step = e.step_and_polarity >> 1;
      const double time = step_start[step] + std::clamp<double>(e.fraction, 0.0, 1.0) * step_length[step];
      stream.push_back(time, static_cast<uint16_t>(e.pixel % scene_.width), static_cast<uint16_t>(e.pixel / scene_.width),
                       (e.step_and_polarity & SIM_EVENT_POSITIVE) ? int8_t{1} : int8_t{-1});
    }
    step_start.clear();
    step_length.clear();
    engine::CommandBatch reset(context_);
    reset.fill(counter_, 0);
    reset.submit_and_wait();
  };

  while (t < duration) {
    const double motion = std::bit_cast<float>(probe_word(0));  // pixels over probe_interval
    if (!std::isfinite(motion)) throw engine::EngineError(fmt::format("simulator: non-finite image motion at t = {} s", t));
    const double speed = motion / probe_interval;  // pixels per second
    double dt = speed > 0 ? scene_.render.max_pixel_motion / speed : scene_.render.max_step;
    dt = std::clamp(dt, scene_.render.min_step, scene_.render.max_step);
    if (t + dt > duration || duration - (t + dt) < 0.25 * scene_.render.min_step) dt = duration - t;
    stats.max_pixel_motion = std::max(stats.max_pixel_motion, speed * dt);

    // One submit per step: the next sample, its events, and the speed probe for the step after.
    const uint32_t step = static_cast<uint32_t>(step_start.size());
    kernels_.render(batch, primitives_, render_push(t + dt), intensity_, depth_);
    batch.barrier();
    kernels_.generate_events(batch, events_push(step, t, dt, global_step, false), intensity_, log_previous_, states_,
                             events_, counter_);
    record_speed_probe(batch, t + dt);
    batch.submit_and_wait();
    step_start.push_back(t);
    step_length.push_back(dt);
    t = dt == duration - t ? duration : t + dt;
    ++global_step;
    ++stats.steps;

    // Events on the device not yet in the stream (0 once flushed: a second flush of the same
    // count would append the block's stale copy again).
    uint32_t pending = probe_word(1);
    if (pending > capacity_)
      throw engine::EngineError(
          fmt::format("simulator: {} events in one block overflow the buffer of {}", pending, capacity_));
    if (pending + pixels_ * kMarginEventsPerPixel > capacity_ || t >= duration) {
      flush(pending);
      pending = 0;
    }

    const auto now = std::chrono::steady_clock::now();
    if (progress && now - last_report >= report_every) {
      last_report = now;
      if (!progress(t, stream.size() + pending)) {
        if (pending > 0) flush(pending);
        break;
      }
    }
  }
  stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (stats_out) *stats_out = stats;
  return stream;
}

}  // namespace e2egs::host::sim
