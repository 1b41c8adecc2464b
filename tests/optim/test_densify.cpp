// Densify + prune on the GPU against the CPU oracle: decisions, order and copies exactly, split
// children to rounding, the capacity rule, edge cases and determinism.

#include "host/gpu/gaussian_densifier.hpp"
#include "tests/gpu_test.hpp"
#include "tests/optim/optim_fixtures.hpp"
#include "tests/reference/optim_reference.hpp"
#include "tests/reference/splat_reference.hpp"

#include <algorithm>
#include <Eigen/Core>
#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

class DensifyTest : public GpuTest {};

struct Scene {
  std::vector<shared::GaussianParams> params, first, second;
  std::vector<shared::GaussianStats> stats;
};

host::DensifySettings test_settings() {
  host::DensifySettings s;
  s.scene_extent = 3.0f;
  s.max_screen_radius = 20;
  return s;
}

// The limits as the host computes them (the documented contract).
float clone_log_limit(const host::DensifySettings& s) { return float(std::log(double(s.percent_dense) * s.scene_extent)); }
float world_log_limit(const host::DensifySettings& s) {
  return float(std::log(double(s.max_world_scale_fraction) * s.scene_extent));
}
float opacity_logit_limit(const host::DensifySettings& s) {
  return float(std::log(double(s.min_opacity) / (1.0 - double(s.min_opacity))));
}

// Every kind of Gaussian: log-scales spread over the clone and world limits, opacities over the
// prune limit, unseen ones, averages around the threshold, radii around the screen limit, a few
// non-finite parameters, and one Gaussian exactly at each limit (which 3DGS's comparisons keep /
// grow).
Scene random_scene(std::mt19937& rng, uint32_t n, const host::DensifySettings& s) {
  Scene scene;
  scene.params = random_gaussians(rng, n);
  // Max log-scale uniform from 1.2 below the clone limit to 0.4 above the world limit (about 30%
  // clone-sized, 60% split-sized, 10% too big); the other two axes up to 1 smaller.
  std::uniform_real_distribution<float> base(clone_log_limit(s) - 1.2f, world_log_limit(s) + 0.4f), below(0.0f, 1.0f);
  std::uniform_int_distribution<int> axis(0, 2);
  for (auto& g : scene.params) {
    const float b = base(rng);
    for (int k = 0; k < 3; ++k) floats(g)[3 + k] = b - below(rng);
    floats(g)[3 + axis(rng)] = b;
  }
  scene.first = random_gradients(rng, n);
  scene.second = random_gradients(rng, n);
  for (auto& v : scene.second)
    for (int k = 0; k < 12; ++k) floats(v)[k] = std::fabs(floats(v)[k]);
  std::uniform_int_distribution<uint32_t> visible(0, 10), radius(0, 24);
  std::uniform_real_distribution<float> ratio(0.2f, 4.0f);
  for (uint32_t i = 0; i < n; ++i) {
    shared::GaussianStats st{};
    st.visible_count = visible(rng);
    st.gradient_norm_sum = s.gradient_threshold * float(st.visible_count) * ratio(rng);
    st.max_radius = radius(rng);
    scene.stats.push_back(st);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  floats(scene.params[5])[2] = nan;
  floats(scene.params[17])[10] = inf;
  floats(scene.params[31])[7] = -inf;
  auto growing = [&](uint32_t i) {
    scene.stats[i] = {s.gradient_threshold * 3.0f, 3, 1};  // exactly at the threshold
    scene.params[i].opacity_logit = 2.0f;
    scene.params[i].log_scale_x = scene.params[i].log_scale_y = scene.params[i].log_scale_z = clone_log_limit(s) - 1.0f;
  };
  growing(40);
  growing(41);
  scene.params[41].log_scale_y = clone_log_limit(s);  // clones, not splits
  growing(42);
  scene.params[42].log_scale_z = world_log_limit(s);  // splits, not pruned
  growing(43);
  scene.params[43].opacity_logit = opacity_logit_limit(s);  // not pruned
  growing(44);
  scene.stats[44].max_radius = s.max_screen_radius;  // not pruned
  scene.stats[45] = {0.0f, 0, 0};                     // never seen: kept
  return scene;
}

host::GaussianModel load(const engine::Context& context, const Scene& scene, uint32_t capacity) {
  host::GaussianModel model(context, capacity);
  model.upload(scene.params);
  model.upload_moments(scene.first, scene.second);
  model.upload_stats(scene.stats);
  return model;
}

void garbage_spares(const engine::Context& context, const host::GaussianModel& model) {
  fill_garbage(context, model.spare_params());
  fill_garbage(context, model.spare_first_moments());
  fill_garbage(context, model.spare_second_moments());
}

// Children's means: float32 exp/log/cos/sin on the device against double. Vulkan allows sin and
// cos an absolute error of 2^-11 and Box-Muller radii reach 5.8, so 4e-3 of the source's largest
// scale (plus 2 ulp of the mean); a wrong random stream or axis is off by ~1 scale. Lavapipe:
// ~1.5e-5 (recorded as worst_child_mean_error_over_scale).
void expect_matches(const reference::DensifyOutput& expected, const host::GaussianModel& model) {
  const host::DensifyResult& r = expected.result;
  ASSERT_EQ(model.count(), r.count);
  const auto p = model.download(), m = model.download_first_moments(), v = model.download_second_moments();
  const shared::GaussianParams zero{};
  double worst_child = 0;
  for (uint32_t o = 0; o < r.count; ++o) {
    const auto& want = expected.params[o];
    if (expected.origin[o] != reference::Origin::Child) {
      ASSERT_TRUE(bit_equal(p[o], want)) << "output " << o << " (from source " << expected.source[o] << ")";
    } else {
      shared::GaussianParams got = p[o];
      const float max_scale = std::exp(std::max({want.log_scale_x, want.log_scale_y, want.log_scale_z}) + std::log(1.6f));
      for (int k = 0; k < 3; ++k) {
        const double err = std::fabs(floats(got)[k] - floats(want)[k]);
        worst_child = std::max(worst_child, err / max_scale);
        ASSERT_LE(err, 4e-3 * max_scale + 2.4e-7 * std::fabs(floats(want)[k])) << "child " << o << " mean " << k;
        floats(got)[k] = floats(want)[k];
      }
      ASSERT_TRUE(bit_equal(got, want)) << "child " << o << ": scale, rotation, opacity or colour differ";
    }
    ASSERT_TRUE(bit_equal(m[o], expected.first[o])) << "first moment of output " << o;
    ASSERT_TRUE(bit_equal(v[o], expected.second[o])) << "second moment of output " << o;
    if (expected.origin[o] != reference::Origin::Kept) {
      ASSERT_TRUE(bit_equal(m[o], zero) && bit_equal(v[o], zero)) << o;
    }
  }
  ::testing::Test::RecordProperty("worst_child_mean_error_over_scale", fmt::format("{:.3g}", worst_child));
}

void expect_result(const host::DensifyResult& got, const host::DensifyResult& want) {
  EXPECT_EQ(got.cloned, want.cloned);
  EXPECT_EQ(got.split, want.split);
  EXPECT_EQ(got.pruned, want.pruned);
  EXPECT_EQ(got.denied, want.denied);
  EXPECT_EQ(got.count, want.count);
}

TEST_F(DensifyTest, DecisionsOrderAndCopiesMatchTheReferenceExactly) {
  std::mt19937 rng(31);
  const host::DensifySettings s = test_settings();
  const uint32_t n = 6000, capacity = 2 * n;
  const Scene scene = random_scene(rng, n, s);
  host::GaussianModel model = load(context(), scene, capacity);
  garbage_spares(context(), model);
  fill_garbage(context(), model.gradients());
  host::Densifier densifier(pipelines(), capacity);
  const uint64_t seed = 0x1234'5678'9abc'def0ull;
  const host::DensifyResult got = densifier.run(model, s, 700, seed);
  const auto expected = reference::densify(scene.params, scene.first, scene.second, scene.stats, s, capacity, 700, seed);
  expect_result(got, expected.result);
  expect_matches(expected, model);
  // Every kind happened, and the limit cases went the documented way.
  EXPECT_GT(got.cloned, 100u);
  EXPECT_GT(got.split, 100u);
  EXPECT_GT(got.pruned, 100u);
  EXPECT_EQ(got.denied, 0u);
  auto origins_of = [&](uint32_t source) {
    std::vector<reference::Origin> o;
    for (size_t k = 0; k < expected.source.size(); ++k)
      if (expected.source[k] == source) o.push_back(expected.origin[k]);
    return o;
  };
  using reference::Origin;
  for (uint32_t i : {5u, 17u, 31u}) EXPECT_TRUE(origins_of(i).empty()) << "non-finite " << i << " survived";
  EXPECT_EQ(origins_of(40), (std::vector{Origin::Kept, Origin::Cloned}));
  EXPECT_EQ(origins_of(41), (std::vector{Origin::Kept, Origin::Cloned}));
  EXPECT_EQ(origins_of(42), (std::vector{Origin::Child, Origin::Child}));
  EXPECT_EQ(origins_of(43), (std::vector{Origin::Kept, Origin::Cloned}));
  EXPECT_EQ(origins_of(44), (std::vector{Origin::Kept, Origin::Cloned}));
  EXPECT_EQ(origins_of(45), (std::vector{Origin::Kept}));

  // Statistics and gradients start again from zero.
  for (const auto& st : model.download_stats()) ASSERT_TRUE(st.gradient_norm_sum == 0 && st.visible_count == 0 && st.max_radius == 0);
  const shared::GaussianParams zero{};
  for (const auto& g : model.download_gradients()) ASSERT_TRUE(bit_equal(g, zero));
}

TEST_F(DensifyTest, GrowthStopsAtTheCapacityInIndexOrder) {
  std::mt19937 rng(32);
  const host::DensifySettings s = test_settings();
  const uint32_t n = 3000;
  const Scene scene = random_scene(rng, n, s);
  for (uint32_t capacity : {n, n + 1, n + 150}) {
    host::GaussianModel model = load(context(), scene, capacity);
    garbage_spares(context(), model);
    host::Densifier densifier(pipelines(), capacity);
    const host::DensifyResult got = densifier.run(model, s, 3, 99);
    const auto expected = reference::densify(scene.params, scene.first, scene.second, scene.stats, s, capacity, 3, 99);
    expect_result(got, expected.result);
    expect_matches(expected, model);
    EXPECT_EQ(got.count, capacity) << "the growth candidates outnumber the free slots";
    EXPECT_GT(got.denied, 0u);
  }
}

TEST_F(DensifyTest, MaxCountCapsGrowthBelowTheModelsCapacity) {
  // mapping.max_gaussians: the model keeps room that densification may not take.
  std::mt19937 rng(34);
  host::DensifySettings s = test_settings();
  const uint32_t n = 3000, capacity = n + 500;
  const Scene scene = random_scene(rng, n, s);
  for (uint32_t max_count : {n + 150, n - 40}) {  // above the count, and below it (the model already holds more)
    s.max_count = max_count;
    host::GaussianModel model = load(context(), scene, capacity);
    garbage_spares(context(), model);
    host::Densifier densifier(pipelines(), capacity);
    const host::DensifyResult got = densifier.run(model, s, 3, 99);
    // The same as a model whose capacity is the budget: max(count, max_count).
    const auto expected =
        reference::densify(scene.params, scene.first, scene.second, scene.stats, s, std::max(n, max_count), 3, 99);
    expect_result(got, expected.result);
    expect_matches(expected, model);
    EXPECT_LE(got.count, std::max(n, max_count));
    EXPECT_GT(got.denied, 0u);
  }
}

TEST_F(DensifyTest, CapacityWithoutPruningAllowsNoGrowth) {
  std::mt19937 rng(33);
  host::DensifySettings s = test_settings();
  Scene scene = random_scene(rng, 500, s);
  s.min_opacity = 0.0f;
  s.max_world_scale_fraction = std::numeric_limits<float>::infinity();
  s.max_screen_radius = 0;
  floats(scene.params[5])[2] = 0.5f;  // all finite: nothing to prune
  floats(scene.params[17])[10] = 0.5f;
  floats(scene.params[31])[7] = 0.5f;
  host::GaussianModel model = load(context(), scene, 500);
  host::Densifier densifier(pipelines(), 500);
  const host::DensifyResult got = densifier.run(model, s, 1, 1);
  EXPECT_EQ(got.pruned, 0u);
  EXPECT_EQ(got.cloned + got.split, 0u);
  EXPECT_GT(got.denied, 100u);
  const auto after = model.download();
  for (uint32_t i = 0; i < 500; ++i) ASSERT_TRUE(bit_equal(after[i], scene.params[i])) << i;
}

TEST_F(DensifyTest, EmptyModelStaysEmpty) {
  host::GaussianModel model(context(), 16);
  host::Densifier densifier(pipelines(), 16);
  const host::DensifyResult r = densifier.run(model, test_settings(), 1, 7);
  EXPECT_EQ(r.count, 0u);
  EXPECT_EQ(r.pruned + r.cloned + r.split + r.denied, 0u);
  EXPECT_EQ(model.count(), 0u);
  EXPECT_TRUE(model.download().empty());
}

TEST_F(DensifyTest, AllPrunedLeavesAnEmptyModelThatCanBeRefilled) {
  std::mt19937 rng(34);
  const host::DensifySettings s = test_settings();
  Scene scene = random_scene(rng, 1000, s);
  for (auto& g : scene.params) g.opacity_logit = -12.0f;
  host::GaussianModel model = load(context(), scene, 1000);
  host::Densifier densifier(pipelines(), 1000);
  const host::DensifyResult r = densifier.run(model, s, 1, 7);
  EXPECT_EQ(r.pruned, 1000u);
  EXPECT_EQ(r.count, 0u);
  EXPECT_EQ(model.count(), 0u);
  EXPECT_EQ(densifier.run(model, s, 2, 7).count, 0u);
  model.upload(random_gaussians(rng, 10));
  EXPECT_EQ(model.count(), 10u);
}

TEST_F(DensifyTest, SameSeedGivesBitIdenticalResultsOverTwoSteps) {
  std::mt19937 rng(35);
  const host::DensifySettings s = test_settings();
  const Scene scene = random_scene(rng, 2500, s);
  std::vector<shared::GaussianParams> runs[3];
  for (int run = 0; run < 3; ++run) {
    host::GaussianModel model = load(context(), scene, 12000);
    garbage_spares(context(), model);
    host::Densifier densifier(pipelines(), 12000);
    const uint64_t seed = run < 2 ? 5 : 6;
    densifier.run(model, s, 100, seed);
    // A second step from the swapped buffers (back to the first set), with fresh statistics.
    std::vector<shared::GaussianStats> stats(model.count(), shared::GaussianStats{s.gradient_threshold, 1, 1});
    model.upload_stats(stats);
    densifier.run(model, s, 200, seed);
    runs[run] = model.download();
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) ASSERT_TRUE(bit_equal(runs[0][i], runs[1][i])) << i;
  ASSERT_EQ(runs[0].size(), runs[2].size());  // the seed moves children, it decides nothing
  size_t differ = 0;
  for (size_t i = 0; i < runs[0].size(); ++i) differ += !bit_equal(runs[0][i], runs[2][i]);
  EXPECT_GT(differ, 100u);
}

// Many copies of one Gaussian, all split: the children's means sample N(mean, R S^2 R^T).
TEST_F(DensifyTest, SplitChildrenSampleTheSourceDistribution) {
  host::DensifySettings s;
  s.scene_extent = 1.0f;  // clone up to 0.01, prune above 0.1
  const uint32_t sources = 5000;
  const Eigen::Vector3d scale(0.08, 0.03, 0.012), mean(0.5, -1.0, 2.0);
  const Eigen::Vector4d q = Eigen::Vector4d(0.9, 0.3, -0.2, 0.25);
  shared::GaussianParams g{float(mean.x()), float(mean.y()), float(mean.z()), float(std::log(scale.x())),
                           float(std::log(scale.y())), float(std::log(scale.z())), float(q[0]), float(q[1]),
                           float(q[2]), float(q[3]), 1.0f, 0.3f};
  host::GaussianModel model(context(), 2 * sources);
  model.upload(std::vector<shared::GaussianParams>(sources, g));
  model.upload_stats(std::vector<shared::GaussianStats>(sources, shared::GaussianStats{1.0f, 1, 1}));
  host::Densifier densifier(pipelines(), 2 * sources);
  const host::DensifyResult r = densifier.run(model, s, 9, 2024);
  ASSERT_EQ(r.split, sources);
  const auto children = model.download();
  ASSERT_EQ(children.size(), 2 * sources);

  const Eigen::Matrix3d R = reference::rotation_from_quaternion_wxyz(q);
  // Standardised offsets z = S^-1 R^T (child - mean): N(0, I) if the children are right.
  std::vector<Eigen::Vector3d> z;
  const float shrink = float(std::log(1.6));
  for (const auto& c : children) {
    ASSERT_EQ(c.log_scale_x, g.log_scale_x - shrink);
    ASSERT_EQ(c.log_scale_y, g.log_scale_y - shrink);
    ASSERT_EQ(c.log_scale_z, g.log_scale_z - shrink);
    z.push_back((R.transpose() * (Eigen::Vector3d(c.mean_x, c.mean_y, c.mean_z) - mean)).cwiseQuotient(scale));
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  double max_norm = 0;
  for (const auto& x : z) {
    sum += x;
    second += x * x.transpose();
    max_norm = std::max(max_norm, x.norm());
  }
  const double count = double(z.size());
  const Eigen::Vector3d sample_mean = sum / count;
  const Eigen::Matrix3d covariance = second / count - sample_mean * sample_mean.transpose();
  // 10 000 samples: the mean's standard error is 0.01, a variance's 0.014, a covariance's 0.01;
  // bounds at about 4 standard errors.
  EXPECT_LT(sample_mean.cwiseAbs().maxCoeff(), 0.04) << sample_mean.transpose();
  EXPECT_LT((covariance - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0.06) << covariance;
  // Box-Muller on a 2^-24 grid cannot go past sqrt(2 ln 2^24) per pair.
  EXPECT_LT(max_norm, std::sqrt(2.0) * std::sqrt(2 * 24 * std::log(2.0)));
  EXPECT_GT(max_norm, 3.0);
  // The two children of one source are independent draws.
  double cross = 0;
  for (uint32_t k = 0; k < sources; ++k) cross += z[2 * k].dot(z[2 * k + 1]) / 3;
  EXPECT_LT(std::fabs(cross / sources), 0.06);
}

TEST_F(DensifyTest, RejectsBadSettingsAndSmallScratch) {
  host::GaussianModel model(context(), 32);
  host::Densifier small(pipelines(), 16);
  EXPECT_THROW(small.run(model, {}, 1, 1), engine::EngineError);
  host::Densifier densifier(pipelines(), 32);
  host::DensifySettings s;
  s.scene_extent = 0.0f;
  EXPECT_THROW(densifier.run(model, s, 1, 1), engine::EngineError);
  s = {};
  s.min_opacity = 1.0f;
  EXPECT_THROW(densifier.run(model, s, 1, 1), engine::EngineError);
}

}  // namespace
}  // namespace e2egs::testing
