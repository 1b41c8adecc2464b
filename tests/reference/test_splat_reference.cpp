// The splatting oracle: closed forms for the forward pass, and central finite differences for
// every gradient of the backward pass (tolerances in reference_fixtures.hpp unless stated).
#include "tests/reference/reference_fixtures.hpp"

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

using reference::Gaussian;
using reference::Image;
using reference::RenderOptions;

Gaussian isotropic(const Eigen::Vector3d& mean, double sigma, double opacity, double intensity) {
  Gaussian g;
  g.mean = mean;
  g.log_scale.setConstant(std::log(sigma));
  g.opacity_logit = std::log(opacity / (1.0 - opacity));
  g.f_dc = (intensity - 0.5) / reference::kShC0;
  return g;
}

// A scalar of every output, with random weights, so one number exercises dL/dI, dL/dA, dL/dD.
struct Weights {
  Image intensity, alpha, depth;
};

Weights random_weights(std::mt19937& rng, const reference::Camera& cam) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto draw = [&] { return Image(Image::NullaryExpr(cam.height, cam.width, [&] { return u(rng); })); };
  Weights w;
  w.intensity = draw();
  w.alpha = draw();
  w.depth = draw();
  return w;
}

double weighted(const reference::RenderResult& r, const Weights& w) {
  return (w.intensity * r.intensity).sum() + (w.alpha * r.alpha).sum() + (w.depth * r.depth).sum();
}

TEST(SplatReference, IsotropicGaussianAtTheImageCentreMatchesTheClosedForm) {
  const reference::Camera cam{20.0, 20.0, 6.0, 5.0, 13, 11};
  const double sigma = 0.1, z = 2.0, opacity = 0.6, c = 0.8, bg = 0.25;
  const std::vector<Gaussian> scene{isotropic({0.0, 0.0, z}, sigma, opacity, c)};
  const auto r = reference::render(scene, cam, Eigen::Isometry3d::Identity(), RenderOptions{bg, 1.0 / 255.0});
  const reference::Projected& p = r.projected[0];
  ASSERT_FALSE(p.culled);
  EXPECT_NEAR(p.mean2d.x(), 6.0, 1e-14);
  EXPECT_NEAR(p.mean2d.y(), 5.0, 1e-14);
  const double var = std::pow(cam.fx * sigma / z, 2) + 0.3;  // J Sigma J^T + 0.3 on the axis
  EXPECT_NEAR(p.conic[0], 1.0 / var, 1e-14);
  EXPECT_NEAR(p.conic[1], 0.0, 1e-14);
  EXPECT_NEAR(p.conic[2], 1.0 / var, 1e-14);
  EXPECT_EQ(p.radius, static_cast<int>(std::ceil(std::sqrt(2.0 * std::log(255.0 * opacity) * var))));
  EXPECT_NEAR(r.intensity(5, 6), c * opacity + (1.0 - opacity) * bg, 1e-14);
  EXPECT_NEAR(r.alpha(5, 6), opacity, 1e-14);
  EXPECT_NEAR(r.depth(5, 6), z * opacity, 1e-14);
  EXPECT_NEAR(r.expected_depth(5, 6), z, 1e-14);
  // Two pixels right, one up: alpha = opacity exp(-|d|^2 / (2 var)).
  const double a = opacity * std::exp(-5.0 / (2.0 * var));
  EXPECT_NEAR(r.intensity(4, 8), c * a + (1.0 - a) * bg, 1e-14);
}

TEST(SplatReference, CullsBehindTheCameraAndBeforeTheNearPlane) {
  const reference::Camera cam = small_camera();
  const std::vector<Gaussian> scene{isotropic({0.0, 0.0, -1.0}, 0.3, 0.6, 0.9),
                                    isotropic({0.0, 0.0, 0.009}, 0.001, 0.6, 0.9),
                                    isotropic({0.0, 0.0, 0.011}, 0.0005, 0.6, 0.9)};
  const auto r = reference::render(scene, cam, Eigen::Isometry3d::Identity(), RenderOptions{0.4, 0.0});
  EXPECT_TRUE(r.projected[0].culled);
  EXPECT_TRUE(r.projected[1].culled);
  EXPECT_FALSE(r.projected[2].culled);
  ASSERT_EQ(r.order, std::vector<int>{2});
  // Without the third, the image is the background everywhere.
  const auto behind = reference::render({scene[0], scene[1]}, cam, Eigen::Isometry3d::Identity(), RenderOptions{0.4, 0.0});
  EXPECT_TRUE((behind.intensity == 0.4).all());
  EXPECT_TRUE((behind.alpha == 0.0).all());
}

// Three opaque layers at the centre pixel: T goes 1, 0.02, 4e-4, and the third would take it to
// 8e-6 < 1e-4, so the pixel stops before it (and never reaches the fourth).
TEST(SplatReference, StopsWithoutTheGaussianThatTakesTBelow1e4) {
  const reference::Camera cam{20.0, 20.0, 6.0, 5.0, 13, 11};
  std::vector<Gaussian> scene;
  const double c[4] = {0.9, 0.2, 0.7, 0.5};
  for (int k = 0; k < 4; ++k) scene.push_back(isotropic({0.0, 0.0, 1.0 + k}, 0.2 * (1 + k), 0.98, c[k]));
  const double bg = 0.3;
  const auto r = reference::render(scene, cam, Eigen::Isometry3d::Identity(), RenderOptions{bg, 1.0 / 255.0});
  EXPECT_EQ(r.stopped_early(5, 6), 1);
  EXPECT_EQ(r.visited(5, 6), 2);
  EXPECT_NEAR(r.transmittance(5, 6), 0.02 * 0.02, 1e-15);
  EXPECT_NEAR(r.intensity(5, 6), 0.98 * c[0] + 0.02 * 0.98 * c[1] + 4e-4 * bg, 1e-14);
  EXPECT_NEAR(r.depth(5, 6), 0.98 * 1.0 + 0.02 * 0.98 * 2.0, 1e-14);
  // A corner pixel sees little of any layer and runs through all four.
  EXPECT_EQ(r.stopped_early(0, 0), 0);
  EXPECT_EQ(r.visited(0, 0), 4);
}

// Front to back by depth whatever the input order; equal depths keep the input order.
TEST(SplatReference, BlendsFrontToBackStableByIndex) {
  const reference::Camera cam{20.0, 20.0, 6.0, 5.0, 13, 11};
  const double bg = 0.1;
  const std::vector<Gaussian> scene{isotropic({0.0, 0.0, 3.0}, 0.3, 0.5, 0.9), isotropic({0.0, 0.0, 2.0}, 0.2, 0.4, 0.3),
                                    isotropic({0.0, 0.0, 3.0}, 0.3, 0.7, 0.6)};
  const auto r = reference::render(scene, cam, Eigen::Isometry3d::Identity(), RenderOptions{bg, 0.0});
  EXPECT_EQ(r.order, (std::vector<int>{1, 0, 2}));
  const double expected = 0.4 * 0.3 + 0.6 * 0.5 * 0.9 + 0.6 * 0.5 * 0.7 * 0.6 + 0.6 * 0.5 * 0.3 * bg;
  EXPECT_NEAR(r.intensity(5, 6), expected, 1e-14);
}

// With the default threshold, alpha >= 1/255 only inside the reported radius.
TEST(SplatReference, RadiusBoundsEveryPixelAboveTheAlphaThreshold) {
  std::mt19937 rng(21);
  const reference::Camera cam = small_camera();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d T = random_pose(rng);
    const auto scene = random_scene(rng, 1, cam, T);
    const auto r = reference::render(scene, cam, T, RenderOptions{0.0, 1.0 / 255.0});
    const reference::Projected& p = r.projected[0];
    for (int j = 0; j < cam.height; ++j) {
      for (int i = 0; i < cam.width; ++i) {
        if (r.alpha(j, i) == 0.0) continue;
        EXPECT_GE(r.alpha(j, i), 1.0 / 255.0);
        EXPECT_LE((Eigen::Vector2d(i, j) - p.mean2d).norm(), p.radius) << "trial " << trial;
      }
    }
  }
}

TEST(SplatReference, NonFiniteGaussiansAreCulledAndDoNotCrash) {
  std::mt19937 rng(22);
  const reference::Camera cam = small_camera();
  const Eigen::Isometry3d T = random_pose(rng);
  const auto clean = random_scene(rng, 3, cam, T);
  auto dirty = clean;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 6; ++k) dirty.push_back(clean[k % 3]);
  dirty[3].mean.x() = nan;
  dirty[4].log_scale.y() = inf;
  dirty[5].rotation.setZero();
  dirty[6].opacity_logit = nan;
  dirty[7].f_dc = -inf;  // intensity max(0, -inf) = 0: a legitimate black Gaussian, kept
  dirty[8].rotation[2] = nan;
  const RenderOptions opt{0.2, 0.0};
  const auto a = reference::render(clean, cam, T, opt);
  const auto b = reference::render(dirty, cam, T, opt);
  for (int k : {3, 4, 5, 6, 8}) EXPECT_TRUE(b.projected[k].culled) << k;
  // The one with intensity 0 is legitimate and only darkens; drop it and compare with the clean scene.
  auto kept = dirty;
  kept.erase(kept.begin() + 7);
  const auto c = reference::render(kept, cam, T, opt);
  EXPECT_TRUE((c.intensity == a.intensity).all());
  EXPECT_TRUE(b.intensity.allFinite());
  const reference::PixelGradients up{Image::Ones(cam.height, cam.width), {}, {}};
  const auto g = reference::render_backward(dirty, cam, T, opt, b, up);
  EXPECT_TRUE(g.pose.allFinite());
  for (int k : {3, 4, 5, 6, 8}) EXPECT_TRUE(g.gaussians[k].mean.isZero()) << k;
  // A NaN pose culls everything.
  Eigen::Isometry3d bad = T;
  bad.translation().x() = nan;
  EXPECT_TRUE(reference::render(clean, cam, bad, opt).order.empty());
}

// Every parameter of several random scenes, the pose delta, and the three kinds of upstream
// gradient at once. Step 1e-6, relative error <= 1e-5 with an absolute floor of 1e-8 (the
// objective is ~10; rounding in the difference is ~1e-9).
TEST(SplatReference, GaussianAndPoseGradientsMatchFiniteDifferences) {
  const reference::Camera cam = small_camera();
  const RenderOptions opt{0.15, 0.0};
  for (int seed = 0; seed < 5; ++seed) {
    std::mt19937 rng(100 + seed);
    const Eigen::Isometry3d T = random_pose(rng);
    auto scene = random_scene(rng, 3 + seed, cam, T);
    const Weights w = random_weights(rng, cam);
    const auto forward = reference::render(scene, cam, T, opt);
    ASSERT_EQ(forward.stopped_early.sum(), 0);
    ASSERT_EQ(forward.order.size(), scene.size());
    const auto grads = reference::render_backward(scene, cam, T, opt, forward, {w.intensity, w.alpha, w.depth});
    const std::vector<double> analytic = flatten(grads.gaussians);
    const auto params = parameters(scene);
    const auto f = [&] { return weighted(reference::render(scene, cam, T, opt), w); };
    for (size_t p = 0; p < params.size(); ++p) {
      expect_derivative(analytic[p], central_difference(f, *params[p].value), {},
                        "seed " + std::to_string(seed) + " " + params[p].name);
    }
    const host::Vector6d numeric =
        pose_difference([&](const Eigen::Isometry3d& P) { return weighted(reference::render(scene, cam, P, opt), w); }, T);
    for (int i = 0; i < 6; ++i) expect_derivative(grads.pose[i], numeric[i], {}, "pose " + std::to_string(i));
  }
}

// The 2D intermediates the GPU exposes: mean2D (pixels), conic (a, b, c; b in both off-diagonal
// entries), activated opacity and intensity, through rasterize() alone.
TEST(SplatReference, ProjectedGradientsMatchFiniteDifferences) {
  const reference::Camera cam = small_camera();
  const RenderOptions opt{0.3, 0.0};
  for (int seed = 0; seed < 3; ++seed) {
    std::mt19937 rng(200 + seed);
    const Eigen::Isometry3d T = random_pose(rng);
    const auto scene = random_scene(rng, 6, cam, T);
    const Weights w = random_weights(rng, cam);
    const auto forward = reference::render(scene, cam, T, opt);
    const auto grads = reference::rasterize_backward(cam, opt, forward, {w.intensity, w.alpha, w.depth});
    std::vector<reference::Projected> projected = forward.projected;
    const auto f = [&] { return weighted(reference::rasterize(projected, cam, opt), w); };
    for (size_t k = 0; k < projected.size(); ++k) {
      const std::string g = "seed " + std::to_string(seed) + " gaussian " + std::to_string(k);
      reference::Projected& p = projected[k];
      for (int a = 0; a < 2; ++a) expect_derivative(grads[k].mean2d[a], central_difference(f, p.mean2d[a]), {}, g + " mean2d");
      for (int a = 0; a < 3; ++a) expect_derivative(grads[k].conic[a], central_difference(f, p.conic[a]), {}, g + " conic");
      expect_derivative(grads[k].opacity, central_difference(f, p.opacity), {}, g + " opacity");
      expect_derivative(grads[k].intensity, central_difference(f, p.intensity), {}, g + " intensity");
      expect_derivative(grads[k].depth, central_difference(f, p.depth), {}, g + " depth");
    }
  }
}

// The clamped branches: a wide Gaussian beyond the tangent clamp (x/z = 2 lim_x, y/z = -1.8 lim_y)
// whose skirt still covers the image; one centred on a pixel with opacity 0.995, so alpha = 0.99
// there; one with intensity clamped to 0. Each branch is smooth away from its switch, so central
// differences still apply, and the clamped directions must come out zero.
TEST(SplatReference, ClampedBranchesMatchFiniteDifferences) {
  const reference::Camera cam = small_camera();
  const RenderOptions opt{0.2, 0.0};
  std::mt19937 rng(300);
  const Eigen::Isometry3d T = random_pose(rng, 0.4, 0.5);
  auto scene = random_scene(rng, 3, cam, T);
  const double lim_x = 1.3 * std::max(cam.cx + 0.5, cam.width - 0.5 - cam.cx) / cam.fx;
  const double lim_y = 1.3 * std::max(cam.cy + 0.5, cam.height - 0.5 - cam.cy) / cam.fy;
  // Depths distinct from each other (equal depths would swap order under a perturbation).
  const double z = 3.5, zp = 2.5;
  Gaussian wide = isotropic(T.inverse(Eigen::Isometry) * Eigen::Vector3d(2.0 * lim_x * z, -1.8 * lim_y * z, z), 1.2, 0.6, 0.8);
  wide.log_scale += Eigen::Vector3d(0.2, -0.1, 0.3);
  wide.rotation = Eigen::Vector4d(0.9, 0.2, -0.3, 0.1);
  scene.push_back(wide);
  Gaussian peak = isotropic(T.inverse(Eigen::Isometry) * Eigen::Vector3d(zp * (4.0 - cam.cx) / cam.fx, zp * (6.0 - cam.cy) / cam.fy, zp),
                            0.12, 0.995, 0.6);
  scene.push_back(peak);
  Gaussian dark = scene[0];
  dark.f_dc = -3.0;  // 0.5 + 0.28 * -3 < 0
  dark.mean += T.linear().transpose() * Eigen::Vector3d(0.3, 0.2, 0.5);
  scene.push_back(dark);

  const Weights w = random_weights(rng, cam);
  const auto forward = reference::render(scene, cam, T, opt);
  ASSERT_EQ(forward.stopped_early.sum(), 0);
  ASSERT_FALSE(forward.projected[3].culled);
  ASSERT_GT(std::abs(forward.projected[3].camera_point.x() / z), lim_x);
  ASSERT_GT(forward.alpha.maxCoeff(), 0.99);
  const auto grads = reference::render_backward(scene, cam, T, opt, forward, {w.intensity, w.alpha, w.depth});
  EXPECT_EQ(grads.gaussians[5].f_dc, 0.0);
  EXPECT_GT(std::abs(grads.projected[3].mean2d.norm()), 0.0);  // the wide one does reach the image
  const std::vector<double> analytic = flatten(grads.gaussians);
  const auto params = parameters(scene);
  const auto f = [&] { return weighted(reference::render(scene, cam, T, opt), w); };
  for (size_t p = 0; p < params.size(); ++p) {
    expect_derivative(analytic[p], central_difference(f, *params[p].value), {}, params[p].name);
  }
  const host::Vector6d numeric =
      pose_difference([&](const Eigen::Isometry3d& P) { return weighted(reference::render(scene, cam, P, opt), w); }, T);
  for (int i = 0; i < 6; ++i) expect_derivative(grads.pose[i], numeric[i], {}, "pose " + std::to_string(i));
}

// At the default threshold the function has jumps, but away from them the gradient is still
// the derivative, and skipped pixels contribute nothing.
TEST(SplatReference, DefaultThresholdGradientsMatchFiniteDifferencesAwayFromTheCutoff) {
  const reference::Camera cam = small_camera();
  const RenderOptions opt{0.15, 1.0 / 255.0};
  std::mt19937 rng(400);
  const Eigen::Isometry3d T = random_pose(rng);
  auto scene = random_scene(rng, 4, cam, T);
  const Weights w = random_weights(rng, cam);
  const auto forward = reference::render(scene, cam, T, opt);
  const auto grads = reference::render_backward(scene, cam, T, opt, forward, {w.intensity, w.alpha, w.depth});
  const std::vector<double> analytic = flatten(grads.gaussians);
  const auto params = parameters(scene);
  const auto f = [&] { return weighted(reference::render(scene, cam, T, opt), w); };
  // A pixel whose alpha sits within ~1e-9 of 1/255 would jump under a 1e-6 step; none does here.
  for (size_t p = 0; p < params.size(); ++p) {
    expect_derivative(analytic[p], central_difference(f, *params[p].value), {}, params[p].name);
  }
}

}  // namespace
}  // namespace e2egs::testing
