#include "host/train/splat_trainer.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace e2egs::host {

using engine::BufferRange;

namespace {

// results_: [LossResult x max_windows][pose 6-vector x 2 per window], pose floats from this offset.
VkDeviceSize pose_offset_bytes(uint32_t max_windows) { return VkDeviceSize{max_windows} * sizeof(shared::LossResult); }

}  // namespace

SplatTrainer::SplatTrainer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
                           uint32_t capacity, GradientAccumulation accumulation, uint32_t max_windows,
                           const SplatBackwardKernel& kernel, uint32_t tile_size)
    : context_(context),
      renderer_(context, cache, camera, capacity, tile_size),
      backward_(context, cache, capacity, renderer_.tiles().size, accumulation, kernel),
      loss_(context, cache, camera.width, camera.height),
      model_(context, capacity),
      adam_(cache),
      density_stats_(cache),
      opacity_reset_(cache),
      densifier_(cache, capacity),
      max_windows_(max_windows),
      frames_{renderer_.make_frame(), renderer_.make_frame()},
      pixel_gradients_{engine::device_buffer<float>(context, camera.plane_stride(), "trainer pixel gradients 0"),
                       engine::device_buffer<float>(context, camera.plane_stride(), "trainer pixel gradients 1")},
      mean2d_gradients_(engine::device_buffer<float>(context, 2 * size_t{capacity}, "trainer mean2d gradients")),
      results_(context, pose_offset_bytes(max_windows) + VkDeviceSize{max_windows} * 12 * sizeof(float),
               engine::MemoryUsage::Device, "trainer losses and pose gradients"),
      readback_(context, results_.size(), engine::MemoryUsage::Readback, "trainer readback") {
  if (max_windows == 0) throw engine::EngineError("trainer: max_windows must be positive");
}

TrainingStepReport SplatTrainer::step(std::span<const TrainingWindow> windows, KnotTrajectory& trajectory,
                                      PoseAdam& pose_adam, const TrainingStepSettings& settings,
                                      engine::Profiler* profiler) {
  if (windows.empty()) throw engine::EngineError("trainer: a step needs at least one event window");
  if (windows.size() > max_windows_)
    throw engine::EngineError(fmt::format("trainer: {} windows, at most {}", windows.size(), max_windows_));
  for (const TrainingWindow& w : windows)
    if (!(w.t0 < w.t1)) throw engine::EngineError(fmt::format("trainer: window [{}, {}] is empty", w.t0, w.t1));

  const uint32_t count = model_.count();
  const uint32_t W = static_cast<uint32_t>(windows.size());
  const float weight = 1.0f / static_cast<float>(W);
  const uint32_t pose_base = static_cast<uint32_t>(pose_offset_bytes(max_windows_) / sizeof(float));

  engine::CommandBatch batch(context_, profiler);
  // Always cleared: the backward adds to them even when only poses are optimised.
  model_.record_clear_gradients(batch);
  batch.barrier();
  auto project = [&](const TrainingWindow& w) {
    renderer_.record_project(batch, frames_[0], model_.params(), count, trajectory.pose_at(w.t0), settings.background);
    renderer_.record_project(batch, frames_[1], model_.params(), count, trajectory.pose_at(w.t1), settings.background);
  };
  project(windows[0]);
  for (uint32_t k = 0; k < W; ++k) {
    batch.submit_and_wait();
    for (SplatFrame& frame : frames_) {
      renderer_.finish_project(frame);
      backward_.reserve(frame);
    }
    renderer_.record_rasterize(batch, frames_[0]);
    renderer_.record_rasterize(batch, frames_[1]);

    EventLossInputs inputs;
    inputs.intensity0 = frames_[0].intensity_plane();
    inputs.intensity1 = frames_[1].intensity_plane();
    if (settings.loss.alpha_threshold > 0) {
      inputs.alpha0 = frames_[0].alpha_plane();
      inputs.alpha1 = frames_[1].alpha_plane();
    }
    inputs.events = windows[k].events;
    inputs.edges = windows[k].edges;
    EventLossOutputs outputs;
    outputs.results = BufferRange(results_, 0, pose_offset_bytes(max_windows_));
    outputs.grad_intensity0 = BufferRange(pixel_gradients_[0]);
    outputs.grad_intensity1 = BufferRange(pixel_gradients_[1]);
    loss_.record(batch, inputs, outputs, settings.loss, k, weight);

    for (int f = 0; f < 2; ++f) {
      SplatBackwardTargets targets;
      targets.param_gradients = BufferRange(model_.gradients());
      targets.mean2d_gradients = BufferRange(mean2d_gradients_);
      targets.pose_gradients = &results_;
      targets.pose_offset = pose_base + 12 * k + 6 * f;
      backward_.record(batch, frames_[f], model_.params(), BufferRange(pixel_gradients_[f]), 0, targets);
      if (settings.density_statistics && count > 0) {
        density_stats_.record(batch, model_, frames_[f].projected(), mean2d_gradients_,
                              ScreenGradientScale::ndc(camera().width, camera().height));
        batch.barrier();
      }
    }
    if (k + 1 < W) project(windows[k + 1]);
  }
  batch.copy(BufferRange(results_), BufferRange(readback_));
  batch.submit_and_wait();

  TrainingStepReport report;
  readback_.invalidate_mapped();
  std::vector<shared::LossResult> losses(W);
  std::memcpy(losses.data(), readback_.mapped(), W * sizeof(shared::LossResult));
  std::vector<float> poses(12 * size_t{W});
  std::memcpy(poses.data(), readback_.mapped() + pose_offset_bytes(max_windows_), poses.size() * sizeof(float));
  for (const shared::LossResult& r : losses) {
    report.loss += r.total / W;
    report.edge += r.edge / W;
    report.dssim += r.dssim / W;
    report.pixels += r.pixels;
  }
  report.knot_gradients.assign(trajectory.size(), Vector6d::Zero());
  for (uint32_t k = 0; k < W; ++k)
    for (int f = 0; f < 2; ++f) {
      Vector6d g;
      for (int c = 0; c < 6; ++c) g[c] = poses[12 * k + 6 * f + c];
      trajectory.accumulate_gradient(f == 0 ? windows[k].t0 : windows[k].t1, g, report.knot_gradients);
    }
  for (const TrainingStepSettings::PosePrior& prior : settings.pose_priors) {
    if (prior.knot >= trajectory.size()) continue;
    const Vector6d xi = se3_log(trajectory.knot(prior.knot) * prior.mean.inverse(Eigen::Isometry));
    const Vector6d pull = prior.precision * xi;
    report.knot_gradients[prior.knot] += pull;
    report.prior += 0.5 * xi.dot(pull);
  }
  report.finite = std::isfinite(report.loss);
  for (const Vector6d& g : report.knot_gradients) report.finite = report.finite && g.allFinite();
  if (!report.finite) return report;  // the caller reports the stage and iteration and restores

  if (settings.update_gaussians && count > 0) {
    engine::CommandBatch update(context_, profiler);
    engine::PassScope pass(update, "adam");
    adam_.record(update, model_, settings.adam, ++gaussian_steps_);
    update.submit_and_wait();
  }
  for (size_t k = settings.first_knot; k <= settings.last_knot && k < trajectory.size(); ++k) {
    Eigen::Isometry3d T = trajectory.knot(k);
    pose_adam.step(k, report.knot_gradients[k], T, settings.pose_learning_rate, settings.pose_epsilon);
    trajectory.set_knot(k, T);
  }
  return report;
}

SplatImages SplatTrainer::render(const Eigen::Isometry3d& T_cw, float background) {
  renderer_.render(frames_[0], model_.params(), model_.count(), T_cw, background);
  return renderer_.download_images(frames_[0]);
}

DensifyResult SplatTrainer::densify(const DensifySettings& settings, uint64_t seed, engine::Profiler* profiler) {
  return densifier_.run(model_, settings, gaussian_steps_, seed, profiler);
}

void SplatTrainer::reset_opacity(float max_opacity) {
  engine::CommandBatch batch(context_);
  opacity_reset_.record(batch, model_, max_opacity);
  batch.submit_and_wait();
}

}  // namespace e2egs::host
