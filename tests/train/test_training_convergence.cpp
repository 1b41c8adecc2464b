// The whole GPU training step (renders at interpolated poses, event loss, backward, Adam on the
// Gaussians, Adam on SE(3) knots) on synthetic problems whose answer is known: target event maps
// rendered from a ground-truth scene along a ground-truth trajectory.

#include "host/geometry/se3.hpp"
#include "host/train/splat_trainer.hpp"
#include "tests/gpu_test.hpp"
#include "tests/reference/loss_reference.hpp"
#include "tests/reference/reference_fixtures.hpp"
#include "tests/splat/gpu_scene.hpp"

#include <cmath>

namespace e2egs::testing {
namespace {

constexpr uint32_t kWidth = 64, kHeight = 48;

host::PinholeCamera camera() { return {56.0f, 56.0f, 31.3f, 23.6f, kWidth, kHeight}; }
reference::Camera reference_camera() { return {56.0, 56.0, 31.3, 23.6, int(kWidth), int(kHeight)}; }

// Ground-truth trajectory: knots at t = 0 and t = 1, 4 cm and 3 degrees apart.
Eigen::Isometry3d gt_start() { return host::make_pose(host::so3_exp(Eigen::Vector3d(0.05, -0.1, 0.02)), {0.1, 0.0, 0.2}); }
Eigen::Isometry3d gt_end() {
  host::Vector6d xi;
  xi << 0.03, -0.02, 0.015, 0.02, 0.04, -0.01;
  return host::se3_exp(xi) * gt_start();
}

// Event windows over the chunk and their measured maps, synthesised from the ground truth (the
// loss's lin-log transform of GPU renders, as a perfect sensor would see it).
struct Targets {
  std::vector<engine::Buffer> maps;
  engine::Buffer edges;
  std::vector<host::TrainingWindow> windows;
};

Targets make_targets(engine::Context& context, engine::PipelineCache& cache,
                     const std::vector<shared::GaussianParams>& gt_scene, const host::KnotTrajectory& gt_trajectory) {
  host::SplatTrainer gt(context, cache, camera(), uint32_t(gt_scene.size()));
  gt.model().upload(gt_scene);
  Targets t;
  t.edges = engine::device_buffer<float>(context, camera().pixels(), "test edges");
  engine::upload(context, t.edges, std::vector<float>(camera().pixels(), 0.0f));
  const std::pair<double, double> spans[] = {{0.0, 1.0}, {0.0, 0.5}, {0.5, 1.0}, {0.25, 0.75}};
  for (auto [t0, t1] : spans) {
    const auto i0 = gt.render(gt_trajectory.pose_at(t0), 0.1f).intensity;
    const auto i1 = gt.render(gt_trajectory.pose_at(t1), 0.1f).intensity;
    std::vector<float> e(i0.size());
    for (size_t k = 0; k < e.size(); ++k)
      e[k] = float(reference::log_intensity(i1[k], reference::LogMode::kLinLog) -
                   reference::log_intensity(i0[k], reference::LogMode::kLinLog));
    t.maps.push_back(engine::device_buffer<float>(context, e.size(), "test event map"));
    engine::upload(context, t.maps.back(), e);
  }
  for (size_t k = 0; k < t.maps.size(); ++k)
    t.windows.push_back({engine::BufferRange(t.maps[k]), engine::BufferRange(t.edges), spans[k].first, spans[k].second});
  return t;
}

host::KnotTrajectory trajectory(const Eigen::Isometry3d& start, const Eigen::Isometry3d& end) {
  host::KnotTrajectory k;
  k.add_knot(0.0, start);
  k.add_knot(1.0, end);
  return k;
}

// Learning rates decay exponentially to `final_fraction` of their start over the run.
double decayed(double lr, int iteration, int iterations, double final_fraction) {
  return lr * std::pow(final_fraction, double(iteration) / double(iterations));
}

TEST_F(GpuTest, TrainingFitsAPerturbedSceneToItsEventMapsWithFixedPoses) {
  std::mt19937 rng(31);
  const auto gt_trajectory = trajectory(gt_start(), gt_end());
  const auto gt = to_gpu(random_scene(rng, 40, reference_camera(), gt_start()));
  Targets targets = make_targets(context(), pipelines(), gt, gt_trajectory);

  auto start = gt;
  std::normal_distribution<float> n;
  for (auto& g : start) {
    g.mean_x += 0.01f * n(rng), g.mean_y += 0.01f * n(rng), g.mean_z += 0.02f * n(rng);
    g.log_scale_x += 0.1f * n(rng), g.log_scale_y += 0.1f * n(rng), g.log_scale_z += 0.1f * n(rng);
    g.opacity_logit += 0.3f * n(rng);
    g.f_dc += 0.3f * n(rng);
  }
  host::SplatTrainer trainer(context(), pipelines(), camera(), uint32_t(start.size()));
  trainer.model().upload(start);
  auto estimate = gt_trajectory;
  host::PoseAdam pose_adam;
  host::TrainingStepSettings settings;
  settings.background = 0.1f;
  settings.loss.beta = 0.0f;
  settings.loss.lambda = 0.2f;
  settings.first_knot = 1, settings.last_knot = 0;  // poses fixed

  const int iterations = 400;
  double first = 0, last = 0;
  for (int it = 0; it < iterations; ++it) {
    const double f = std::pow(0.05, double(it) / iterations);
    settings.adam.lr_means = float(2e-3 * f);
    settings.adam.lr_log_scales = float(1e-2 * f);
    settings.adam.lr_rotation = float(1e-2 * f);
    settings.adam.lr_opacity = float(3e-2 * f);
    settings.adam.lr_f_dc = float(2e-2 * f);
    const auto report = trainer.step(targets.windows, estimate, pose_adam, settings);
    ASSERT_TRUE(report.finite) << "iteration " << it;
    if (it == 0) first = report.loss;
    last = report.loss;
  }
  EXPECT_GT(first, 0.0);
  EXPECT_LE(last, first / 100.0) << "loss " << first << " -> " << last;
  EXPECT_TRUE(estimate.knot(1).isApprox(gt_end(), 1e-12));  // the poses were not touched
}

// A pose-only step on knot 1 (the scene fixed), as tracking runs it.
host::TrainingStepSettings pose_only_settings() {
  host::TrainingStepSettings settings;
  settings.background = 0.1f;
  settings.loss.beta = 0.0f;
  settings.update_gaussians = false;
  settings.first_knot = settings.last_knot = 1;
  return settings;
}

TEST_F(GpuTest, TrainingRecoversAPosePerturbedByFiveDegreesAndFiveCentimetres) {
  std::mt19937 rng(12);
  const auto gt_trajectory = trajectory(gt_start(), gt_end());
  // Larger Gaussians than random_scene's, so that a 5 degree error (about 5 px here) still
  // overlaps the right structure.
  // Depths spread over 1 to 4 (random_scene's 2 to 4, every other one pulled closer): parallax
  // separates a rotation from the translation that shifts the image alike.
  auto scene = random_scene(rng, 120, reference_camera(), gt_start());
  for (size_t k = 0; k < scene.size(); ++k) {
    scene[k].log_scale.array() += std::log(2.0);
    if (k % 2 == 0) {
      const Eigen::Vector3d p = gt_start() * scene[k].mean;
      scene[k].mean = gt_start().inverse() * (0.5 * p);
      scene[k].log_scale.array() += std::log(0.5);
    }
  }
  const auto gt = to_gpu(scene);
  Targets targets = make_targets(context(), pipelines(), gt, gt_trajectory);

  host::Vector6d error;
  error << 0.03, -0.03, 0.028, 0.05, -0.05, 0.05;  // 5.0 cm, 5.0 degrees
  error.head<3>() *= 0.05 / error.head<3>().norm();
  error.tail<3>() *= (5.0 * M_PI / 180.0) / error.tail<3>().norm();
  auto estimate = trajectory(gt_start(), host::perturb(error, gt_end()));

  host::SplatTrainer trainer(context(), pipelines(), camera(), uint32_t(gt.size()));
  trainer.model().upload(gt);
  host::PoseAdam pose_adam;
  host::TrainingStepSettings settings = pose_only_settings();
  settings.loss.lambda = 0.2f;
  const int iterations = 400;
  for (int it = 0; it < iterations; ++it) {
    // Full rate for half the run, then an exponential decay that settles Adam's jitter.
    settings.pose_learning_rate = it < iterations / 2 ? 3e-3 : decayed(3e-3, it - iterations / 2, iterations / 2, 0.01);
    ASSERT_TRUE(trainer.step(targets.windows, estimate, pose_adam, settings).finite) << "iteration " << it;
  }
  const host::Vector6d residual = host::se3_log(estimate.knot(1) * gt_end().inverse());
  // The camera-centre error: the residual's translation part is in the world frame of T_cw.
  const Eigen::Vector3d centre_error = estimate.knot(1).inverse().translation() - gt_end().inverse().translation();
  EXPECT_LT(residual.tail<3>().norm() * 180.0 / M_PI, 0.1) << residual.transpose();
  EXPECT_LT(centre_error.norm(), 1e-3) << centre_error.transpose();
  EXPECT_TRUE(estimate.knot(0).isApprox(gt_start(), 1e-12));  // knot 0 stayed fixed
}

// A pose prior is part of the objective: its energy is reported as 1/2 xi^T P xi, and where it
// outweighs the (here perfectly fitted) events, the knot settles at the prior's mean. P couples a
// step with a turn, as the flow-stiffness priors do.
TEST_F(GpuTest, APosePriorPullsTheKnotToItsMean) {
  std::mt19937 rng(5);
  const auto gt_trajectory = trajectory(gt_start(), gt_end());
  const auto gt = to_gpu(random_scene(rng, 80, reference_camera(), gt_start()));
  Targets targets = make_targets(context(), pipelines(), gt, gt_trajectory);

  host::Vector6d offset;
  offset << 0.006, -0.004, 0.005, 0.01, 0.0, -0.012;  // 0.9 cm, 0.9 degrees
  const Eigen::Isometry3d prior_mean = host::perturb(offset, gt_end());
  auto estimate = trajectory(gt_start(), gt_end());

  host::SplatTrainer trainer(context(), pipelines(), camera(), uint32_t(gt.size()));
  trainer.model().upload(gt);
  host::PoseAdam pose_adam;
  host::TrainingStepSettings settings = pose_only_settings();
  host::Vector6d diagonal;
  diagonal << 1e6, 2e6, 3e6, 4e6, 5e6, 6e6;
  host::Matrix6d precision = diagonal.asDiagonal();
  precision(0, 4) = precision(4, 0) = 1.5e6;  // positive definite: 1e6 * 5e6 > 1.5e6^2
  precision(1, 3) = precision(3, 1) = -1e6;
  settings.pose_priors.push_back({1, prior_mean, precision});

  const host::Vector6d xi0 = host::se3_log(estimate.knot(1) * prior_mean.inverse());
  settings.pose_learning_rate = 0.0;  // a step of zero length: the report at the start
  const auto first = trainer.step(targets.windows, estimate, pose_adam, settings);
  ASSERT_TRUE(first.finite);
  EXPECT_NEAR(first.prior, 0.5 * xi0.dot(precision * xi0), 1e-9 * first.prior);

  const int iterations = 200;
  for (int it = 0; it < iterations; ++it) {
    settings.pose_learning_rate = it < iterations / 2 ? 1e-3 : decayed(1e-3, it - iterations / 2, iterations / 2, 0.01);
    ASSERT_TRUE(trainer.step(targets.windows, estimate, pose_adam, settings).finite) << "iteration " << it;
  }
  const host::Vector6d residual = host::se3_log(estimate.knot(1) * prior_mean.inverse());
  EXPECT_LT(residual.tail<3>().norm() * 180.0 / M_PI, 0.02) << residual.transpose();
  EXPECT_LT(residual.head<3>().norm(), 2e-4) << residual.transpose();
  EXPECT_TRUE(estimate.knot(0).isApprox(gt_start(), 1e-12));
}

}  // namespace
}  // namespace e2egs::testing
