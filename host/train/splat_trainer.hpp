#pragma once
// One optimisation step of E2EGS over a batch of event windows, and what the pipeline needs
// around it (render a view, densify, reset opacities). For each window [t0, t1]:
//   T_a = trajectory.pose_at(t0), T_b = trajectory.pose_at(t1), I0 = render(T_a), I1 = render(T_b),
//   loss = EventLoss(E_hat = L(I1) - L(I0), E, M) / windows,
// backward through both renders into the Gaussians' gradients and two pose 6-vectors, which the
// host pulls back to the trajectory knots. Then Adam on the Gaussians (GPU) and on the knots being
// optimised (host, SE(3)).
//
// Scheduling: window w's rasterisation, loss and backward share one submit with window w+1's
// projection (barriers order the reuse of the two frames), so a step of W windows costs W + 1
// submits and one small readback (losses and pose gradients); the Gaussians never leave the GPU.

#include "engine/commands.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/geometry/knot_trajectory.hpp"
#include "host/gpu/event_loss.hpp"
#include "host/gpu/gaussian_densifier.hpp"
#include "host/gpu/gaussian_model.hpp"
#include "host/gpu/gaussian_optimizer.hpp"
#include "host/gpu/splat_backward.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/train/pose_adam.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

// A measured event window on the device.
struct TrainingWindow {
  engine::BufferRange events;  // E, width * height floats (row-major)
  engine::BufferRange edges;   // M in [0, 1]; unused when the loss has beta = 0
  double t0 = 0.0, t1 = 0.0;   // seconds, t0 < t1
};

struct TrainingStepSettings {
  EventLossSettings loss;
  float background = 0.0f;
  // Gaussians: Adam with these rates when update_gaussians.
  bool update_gaussians = true;
  AdamSettings adam;
  // Accumulate densification statistics from this step's renders.
  bool density_statistics = false;
  // Knots [first_knot, last_knot] take a pose step (none when first_knot > last_knot).
  size_t first_knot = 1, last_knot = 0;
  double pose_learning_rate = 1e-4;
  double pose_epsilon = PoseAdamSettings{}.epsilon;  // the knots' Adam epsilon for this step
  // Gaussian priors on knots, added to the loss as 1/2 xi^T precision xi with
  // xi = Log(T_knot mean^-1) ([rho; theta], the frame of the left perturbation; precision symmetric,
  // positive semi-definite): tracking's constant-velocity prior, bundle adjustment's smoothness.
  // Their gradient, precision xi (exact to first order in xi), joins the knot's before the Adam step.
  struct PosePrior {
    size_t knot = 0;
    Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
    Matrix6d precision = Matrix6d::Zero();
  };
  std::vector<PosePrior> pose_priors;
};

struct TrainingStepReport {
  double loss = 0.0, edge = 0.0, dssim = 0.0;  // means over the windows
  double prior = 0.0;                           // the pose priors' energy (not in loss)
  uint32_t pixels = 0;                          // |Omega| summed over the windows
  std::vector<Vector6d> knot_gradients;         // one per knot of the trajectory
  bool finite = true;                           // false: a loss or gradient was NaN / Inf, nothing was updated
};

class SplatTrainer {
 public:
  SplatTrainer(const engine::Context& context, engine::PipelineCache& cache, const PinholeCamera& camera,
               uint32_t capacity, GradientAccumulation accumulation = GradientAccumulation::EntrySlots,
               uint32_t max_windows = 8, const SplatBackwardKernel& kernel = {}, uint32_t tile_size = 0);

  GaussianModel& model() noexcept { return model_; }
  const GaussianModel& model() const noexcept { return model_; }
  const PinholeCamera& camera() const noexcept { return renderer_.camera(); }
  uint32_t tile_size() const noexcept { return renderer_.tiles().size; }
  uint32_t gaussian_steps() const noexcept { return gaussian_steps_; }

  // One step (see the top of this file). With update_gaussians false the Gaussians and their Adam
  // state are left alone. Knot poses are updated in `trajectory` through `pose_adam`.
  TrainingStepReport step(std::span<const TrainingWindow> windows, KnotTrajectory& trajectory, PoseAdam& pose_adam,
                          const TrainingStepSettings& settings, engine::Profiler* profiler = nullptr);

  // E_hat of the last window of the last step (for inspection dumps).
  std::vector<float> last_events_hat() const { return loss_.download_events_hat(); }

  // Renders the current scene from T_cw (for dumps, novel views and evaluation).
  SplatImages render(const Eigen::Isometry3d& T_cw, float background);

  // Densify + prune from the statistics collected since the last call, then zeroes them.
  DensifyResult densify(const DensifySettings& settings, uint64_t seed, engine::Profiler* profiler = nullptr);
  void reset_opacity(float max_opacity);

 private:
  const engine::Context& context_;
  SplatRenderer renderer_;
  SplatBackward backward_;
  EventLoss loss_;
  GaussianModel model_;
  Adam adam_;
  DensityStats density_stats_;
  OpacityReset opacity_reset_;
  Densifier densifier_;
  uint32_t max_windows_;
  SplatFrame frames_[2];
  engine::Buffer pixel_gradients_[2];
  engine::Buffer mean2d_gradients_;
  engine::Buffer results_;   // LossResult per window, then 12 floats of pose gradients per window
  engine::Buffer readback_;
  uint32_t gaussian_steps_ = 0;
};

}  // namespace e2egs::host
