// The whole training objective: two renders at interpolated poses, event synthesis and the loss,
// against central finite differences in every Gaussian parameter and both knots, for each loss
// term alone and combined and both log modes (tolerances in reference_fixtures.hpp).
#include "tests/reference/objective_reference.hpp"
#include "tests/reference/reference_fixtures.hpp"

namespace e2egs::testing {
namespace {

using reference::Image;
using reference::LogMode;

struct Case {
  LogMode mode;
  double lambda;
  bool masked;
  const char* name;
};

// A measured event map from a slightly different scene, so that the loss is not at a minimum.
reference::ObjectiveInputs make_inputs(std::mt19937& rng, const reference::Camera& cam, const Case& c,
                                       const std::vector<reference::Gaussian>& scene, const Eigen::Isometry3d& T0,
                                       const Eigen::Isometry3d& T1) {
  reference::ObjectiveInputs in;
  in.camera = cam;
  // Lin-log: a dark background (255 * 0.05 < 20) puts the uncovered pixels on the linear branch.
  in.render = {c.mode == LogMode::kLinLog ? 0.05 : 0.15, 0.0};
  in.log_mode = c.mode;
  in.beta = 2.5;
  in.lambda = c.lambda;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto truth = scene;
  for (auto& g : truth) g.mean += 0.05 * Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
  const auto r0 = reference::render(truth, cam, reference::interpolate_pose(T0, T1, 0.1), in.render);
  const auto r1 = reference::render(truth, cam, reference::interpolate_pose(T0, T1, 0.9), in.render);
  in.events = reference::synthesize_events(r0.intensity, r1.intensity, c.mode) +
              Image(Image::NullaryExpr(cam.height, cam.width, [&] { return 0.05 * (u(rng) - 0.5); }));
  in.edges = Image::NullaryExpr(cam.height, cam.width, [&] { return u(rng); });
  if (c.masked) in.mask = Image::NullaryExpr(cam.height, cam.width, [&] { return u(rng) < 0.75 ? 1.0 : 0.0; });
  return in;
}

TEST(ObjectiveReference, GaussianAndKnotGradientsMatchFiniteDifferences) {
  const reference::Camera cam = small_camera();
  const Case cases[] = {{LogMode::kLinLog, 0.0, false, "linlog edge"},
                        {LogMode::kLinLog, 1.0, true, "linlog dssim"},
                        {LogMode::kLinLog, 0.2, true, "linlog combined"},
                        {LogMode::kLog, 0.0, true, "log edge"},
                        {LogMode::kLog, 1.0, false, "log dssim"},
                        {LogMode::kLog, 0.2, true, "log combined"}};
  int seed = 0;
  for (const Case& c : cases) {
    std::mt19937 rng(600 + seed++);
    const Eigen::Isometry3d T0 = random_pose(rng);
    const Eigen::Isometry3d T1 = random_pose(rng, 0.08, 0.1) * T0;  // a chunk's worth of motion
    auto scene = random_scene(rng, 4 + seed % 4, cam, T0);
    const reference::ObjectiveInputs in = make_inputs(rng, cam, c, scene, T0, T1);
    const double tau0 = 0.15, tau1 = 0.8;
    const auto r = reference::training_objective(scene, T0, T1, tau0, tau1, in);
    ASSERT_EQ(r.render0.stopped_early.sum() + r.render1.stopped_early.sum(), 0) << c.name;
    ASSERT_EQ(r.render0.order.size(), scene.size()) << c.name;
    ASSERT_GT(r.loss.total, 0.0) << c.name;

    const std::vector<double> analytic = flatten(r.gaussians);
    const auto params = parameters(scene);
    const auto f = [&] { return reference::training_objective(scene, T0, T1, tau0, tau1, in).loss.total; };
    for (size_t p = 0; p < params.size(); ++p) {
      expect_derivative(analytic[p], central_difference(f, *params[p].value), {},
                        std::string(c.name) + " " + params[p].name);
    }
    const host::Vector6d k0 = pose_difference(
        [&](const Eigen::Isometry3d& P) { return reference::training_objective(scene, P, T1, tau0, tau1, in).loss.total; },
        T0);
    const host::Vector6d k1 = pose_difference(
        [&](const Eigen::Isometry3d& P) { return reference::training_objective(scene, T0, P, tau0, tau1, in).loss.total; },
        T1);
    for (int i = 0; i < 6; ++i) {
      expect_derivative(r.knots.knot0[i], k0[i], {}, std::string(c.name) + " knot0 " + std::to_string(i));
      expect_derivative(r.knots.knot1[i], k1[i], {}, std::string(c.name) + " knot1 " + std::to_string(i));
    }
  }
}

// The pieces add up: the objective's loss is event_loss of the synthesised map, and its
// per-render pose gradients pulled back through the knots are its knot gradients.
TEST(ObjectiveReference, ComposesTheRendersTheEventsAndTheLoss) {
  const reference::Camera cam = small_camera();
  std::mt19937 rng(700);
  const Eigen::Isometry3d T0 = random_pose(rng), T1 = random_pose(rng, 0.1, 0.1) * T0;
  const auto scene = random_scene(rng, 5, cam, T0);
  const reference::ObjectiveInputs in = make_inputs(rng, cam, {LogMode::kLinLog, 0.3, true, ""}, scene, T0, T1);
  const auto r = reference::training_objective(scene, T0, T1, 0.2, 0.7, in);
  const auto r0 = reference::render(scene, cam, reference::interpolate_pose(T0, T1, 0.2), in.render);
  EXPECT_TRUE((r0.intensity == r.render0.intensity).all());
  const Image e_hat = reference::synthesize_events(r.render0.intensity, r.render1.intensity, LogMode::kLinLog);
  EXPECT_EQ(reference::event_loss(e_hat, in.events, in.edges, in.mask, in.beta, in.lambda).total, r.loss.total);
  const auto a = reference::knot_gradients(T0, T1, 0.2, r.pose0), b = reference::knot_gradients(T0, T1, 0.7, r.pose1);
  EXPECT_LT((a.knot0 + b.knot0 - r.knots.knot0).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((a.knot1 + b.knot1 - r.knots.knot1).cwiseAbs().maxCoeff(), 1e-14);
}

}  // namespace
}  // namespace e2egs::testing
