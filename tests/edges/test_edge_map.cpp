#include "host/edges/edge_baselines.hpp"
#include "host/edges/edge_map.hpp"
#include "tests/edges/edge_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace e2egs::testing {
namespace {

using host::EdgeMapParams;
using host::SensorSize;

void expect_invalid(const std::function<void()>& call, const std::string& fragment) {
  try {
    call();
    ADD_FAILURE() << "no exception, expected one mentioning \"" << fragment << "\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(EdgeMap, PatchGridCoversTheImage) {
  EXPECT_EQ(host::patch_stride(16, 0.5), 8u);
  EXPECT_EQ(host::patch_stride(16, 0.75), 4u);
  EXPECT_EQ(host::patch_stride(16, 0.0), 16u);
  EXPECT_EQ(host::patch_stride(16, 0.99), 1u);  // round(0.16) = 0, clamped to 1
  EXPECT_EQ(host::patch_origins(128, 16, 8), (std::vector<uint32_t>{0, 8, 16, 24, 32, 40, 48, 56, 64, 72, 80, 88, 96, 104, 112}));
  EXPECT_EQ(host::patch_origins(100, 16, 8), (std::vector<uint32_t>{0, 8, 16, 24, 32, 40, 48, 56, 64, 72, 80, 84}));
  EXPECT_EQ(host::patch_origins(16, 16, 8), (std::vector<uint32_t>{0}));
  for (uint32_t extent : {16u, 17u, 31u, 100u, 101u})
    for (uint32_t stride : {1u, 5u, 8u, 16u}) {
      std::vector<int> covered(extent, 0);
      for (uint32_t o : host::patch_origins(extent, 16, stride))
        for (uint32_t i = o; i < o + 16; ++i) ++covered.at(i);
      for (uint32_t i = 0; i < extent; ++i) EXPECT_GT(covered[i], 0) << extent << " " << stride << " " << i;
    }
}

// The map lights up along the swept edge and stays zero in the noise far from it: beyond the blur
// of E (radius 3), a patch (up to p sqrt 2 across for a tilted edge), the post blur radius (3) and
// the closing (1). Inside the edge patches the per-pixel refinement keeps the support on the
// edge: a map constant on patches (the paper's M_raw read literally) would mark the whole band of
// edge patches, up to a patch width beside the sweep. Otsu and median + k MAD make no edge patch
// of noise alone here, so M is exactly zero far from the sweep. The default rule caps tau at 3
// sigmas above the background, measured from its lower side; the max over t skews the
// background's upper side, and of these 2 % noise maps (sparse: ten events per patch and window
// pair) 9..10 noise patches of 165 lie above the cap. The pixel gate removes all but a few
// coincidences of noise events in them: measured 0.2..0.5 % of the far pixels marked and
// 1.5..3.4 % of the support off the sweep (with pixel_k = 0: 5..10 % and 26..32 %).
TEST(EdgeMap, MovingEdgeLightsUpAndNoiseDoesNot) {
  for (host::PatchThresholdRule rule :
       {host::PatchThresholdRule::OtsuNoiseFloor, host::PatchThresholdRule::Otsu, host::PatchThresholdRule::MedianMad})
    for (double phi : {0.0, std::numbers::pi / 6, std::numbers::pi / 2}) {
      MovingEdge edge;
      edge.phi = phi;
      if (phi > 1.0) edge.c0 = 30.0;  // horizontal edge in the 96-row image
      EdgeMapParams params;
      params.rule = rule;
      const auto r = host::compute_edge_map({edge.width, edge.height}, edge.maps(), params);
      const std::string what = "phi " + std::to_string(phi) + " rule " + std::to_string(int(rule));
      EXPECT_GT(r.edge_patches, 0u) << what;
      const bool floor_rule = rule == host::PatchThresholdRule::OtsuNoiseFloor;
      double sum_on = 0.0, min_on = 1.0;
      size_t on = 0, support = 0, support_near = 0, far = 0, far_marked = 0;
      for (uint32_t y = 0; y < edge.height; ++y)
        for (uint32_t x = 0; x < edge.width; ++x) {
          const double m = r.map.at(x, y), dist = edge.distance_from_sweep(x, y);
          if (dist == 0.0) {  // on the sweep
            sum_on += m;
            min_on = std::min(min_on, m);
            ++on;
          }
          if (dist > 3 + 16 * std::sqrt(2.0) + 3 + 1) {
            ++far;
            far_marked += m > 0.0 ? 1 : 0;
            if (!floor_rule) { EXPECT_EQ(m, 0.0) << what << " at " << x << "," << y; }
          }
          if (r.post.support.at(x, y)) {
            ++support;
            support_near += dist <= 3.0 ? 1 : 0;  // within the blur of E
          }
        }
      EXPECT_GT(min_on, 0.2) << what;        // every swept pixel is marked
      EXPECT_GT(sum_on / on, 0.4) << what;   // and strongly on average
      // Measured: every support pixel but one lies within 3 px (patch-constant M_raw: about half).
      EXPECT_GE(double(support_near), (floor_rule ? 0.95 : 0.99) * double(support)) << what;
      EXPECT_LE(double(far_marked), 0.01 * double(far)) << what;
      // Every edge patch reaches the sweep blurred by G_sigma (radius 3); noise alone makes none.
      for (const auto& patch : r.patches) {
        if (!patch.edge || floor_rule) continue;
        double nearest = std::numeric_limits<double>::infinity();
        for (uint32_t y = patch.y; y < patch.y + r.patch_size; ++y)
          for (uint32_t x = patch.x; x < patch.x + r.patch_size; ++x) nearest = std::min(nearest, edge.distance_from_sweep(x, y));
        EXPECT_LE(nearest, 3.0) << what << " patch " << patch.x << "," << patch.y;
      }
      EXPECT_GE(*std::min_element(r.map.values.begin(), r.map.values.end()), 0.0);
      EXPECT_EQ(*std::max_element(r.map.values.begin(), r.map.values.end()), 1.0);
      EXPECT_EQ(*std::max_element(r.raw.values.begin(), r.raw.values.end()), 1.0);
    }
}

// tau splits log C: scores three decades apart in three clusters (quiet patches, faint edges,
// dense texture) put the faint edges with the texture, where Otsu on the linear scores would have
// split the dense cluster from everything else (between 0.01 and 1).
TEST(EdgeMap, PatchThresholdWorksOnLogScores) {
  std::vector<double> scores(10, 1e-4);
  scores.insert(scores.end(), 5, 1e-2);
  scores.insert(scores.end(), 2, 1.0);
  scores.insert(scores.end(), 4, 0.0);  // patches without a temporal change take no part
  EdgeMapParams params;
  params.rule = host::PatchThresholdRule::Otsu;
  EXPECT_NEAR(host::patch_threshold(scores, params), 1e-3, 1e-12);  // geometric midpoint
  EXPECT_NEAR(host::otsu_threshold(scores).value(), 0.505, 1e-12);
  params.rule = host::PatchThresholdRule::MedianMad;
  params.mad_k = 1.0;
  // log C: median of the 17 positive scores is log 1e-4, MAD = 0 (more than half equal).
  EXPECT_NEAR(host::patch_threshold(scores, params), 1e-4, 1e-16);
  params.rule = host::PatchThresholdRule::Otsu;
  // No split: the largest score, which no patch exceeds; no positive score: 0.
  EXPECT_EQ(host::patch_threshold(std::vector<double>{0.0, 0.5, 0.5}, params), 0.5);
  EXPECT_EQ(host::patch_threshold(std::vector<double>{0.0, 0.0}, params), 0.0);
}

// Quantiles of N(mean, sigma) at (i + 0.5) / n: a sample with exactly that distribution, without
// a random generator (bisection on erfc).
std::vector<double> normal_sample(size_t n, double mean, double sigma) {
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    const double p = (double(i) + 0.5) / double(n);
    double lo = -10.0, hi = 10.0;
    for (int k = 0; k < 100; ++k) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    out.push_back(mean + sigma * 0.5 * (lo + hi));
  }
  return out;
}

std::vector<double> exp_of(const std::vector<double>& logs) {
  std::vector<double> out;
  for (double l : logs) out.push_back(std::exp(l));
  return out;
}

// The office case under noise (README): three populations of log C, a tight noise background
// (70 %), a moderate texture 1.5 nats above it (15 %) and a dense one 4 nats above it (15 %).
// Otsu alone splits between the two textures and loses the moderate one; the noise floor finds
// the background's mode and sigma from its lower half and caps tau at 3 sigmas above it, which
// keeps both textures but the moderate one's lower tail, and no more than 0.2 % of the background.
TEST(EdgeMap, NoiseFloorRuleKeepsTheMiddlePopulation) {
  std::vector<double> logs = normal_sample(700, -8.0, 0.25);
  const std::vector<double> middle = normal_sample(150, -6.5, 0.3), dense = normal_sample(150, -4.0, 0.3);
  logs.insert(logs.end(), middle.begin(), middle.end());
  logs.insert(logs.end(), dense.begin(), dense.end());
  const std::vector<double> scores = exp_of(logs);
  const host::NoiseFloor floor = host::patch_noise_floor(scores, 3.0);
  EXPECT_NEAR(floor.mode, -8.0, 0.05);
  EXPECT_NEAR(floor.spread, 0.25, 0.03);
  EXPECT_NEAR(std::log(floor.threshold), floor.mode + 3.0 * floor.spread, 1e-12);
  EdgeMapParams otsu;
  otsu.rule = host::PatchThresholdRule::Otsu;
  const double tau_otsu = host::patch_threshold(scores, otsu);
  EXPECT_GT(std::log(tau_otsu), -6.0);  // between the textures
  const EdgeMapParams params;           // the default rule
  EXPECT_EQ(params.rule, host::PatchThresholdRule::OtsuNoiseFloor);
  const double tau = host::patch_threshold(scores, params);
  EXPECT_DOUBLE_EQ(tau, floor.threshold);
  size_t background_kept = 0, middle_kept = 0, dense_kept = 0, middle_otsu = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    (i < 700 ? background_kept : i < 850 ? middle_kept : dense_kept) += scores[i] > tau ? 1 : 0;
    middle_otsu += i >= 700 && i < 850 && scores[i] > tau_otsu ? 1 : 0;
  }
  EXPECT_EQ(dense_kept, 150u);
  EXPECT_GE(middle_kept, 140u);  // the cap, -7.25, lies 2.5 sigmas below the middle's mean
  EXPECT_LE(middle_otsu, 10u);
  EXPECT_LE(background_kept, 2u);  // 0.13 % of a normal lies 3 sigmas above its mean
  // Scale invariance: C scaled by s^2 scales tau by s^2.
  std::vector<double> scaled = scores;
  for (double& c : scaled) c *= 49.0;
  EXPECT_NEAR(host::patch_threshold(scaled, params), 49.0 * tau, 1e-9 * tau);
}

// Without a tight background (no sensor noise: weak texture spread over decades) the cap lies
// above Otsu's split and the rule is Otsu. A few almost empty patches far below the background
// pull Otsu's split under the background's mode; the rule bounds tau below by the mode.
TEST(EdgeMap, NoiseFloorRuleIsOtsuWithoutTightBackgroundAndAtLeastTheMode) {
  std::vector<double> logs = normal_sample(600, -9.0, 1.2);
  const std::vector<double> edges = normal_sample(200, -4.0, 0.3);
  logs.insert(logs.end(), edges.begin(), edges.end());
  EdgeMapParams otsu, params;
  otsu.rule = host::PatchThresholdRule::Otsu;
  const std::vector<double> scores = exp_of(logs);
  EXPECT_DOUBLE_EQ(host::patch_threshold(scores, params), host::patch_threshold(scores, otsu));
  std::vector<double> outliers = logs;
  outliers.insert(outliers.end(), 400, -30.0);
  const std::vector<double> with_outliers = exp_of(outliers);
  const host::NoiseFloor floor = host::patch_noise_floor(with_outliers, params.noise_k);
  EXPECT_LT(host::patch_threshold(with_outliers, otsu), std::exp(floor.mode));
  EXPECT_DOUBLE_EQ(host::patch_threshold(with_outliers, params), std::exp(floor.mode));
  // Degenerate inputs as for Otsu: no positive score gives 0; one distinct value gives that value.
  EXPECT_EQ(host::patch_threshold(std::vector<double>{0.0, 0.0}, params), 0.0);
  EXPECT_EQ(host::patch_threshold(std::vector<double>{0.0, 0.5, 0.5}, params), 0.5);
  EXPECT_EQ(host::patch_noise_floor(std::vector<double>{0.0}, 3.0).threshold, 0.0);
}

// The one-pass thresholds (what the edge maps use) agree with the functions that take each alone.
TEST(EdgeMap, OnePassThresholdsAgreeWithEachRuleAlone) {
  std::vector<double> logs = normal_sample(500, -9.0, 0.4);
  const std::vector<double> edges = normal_sample(150, -4.0, 0.3);
  logs.insert(logs.end(), edges.begin(), edges.end());
  std::vector<double> scores = exp_of(logs), peaks;
  scores.push_back(0.0);
  for (size_t i = 0; i < scores.size(); ++i) peaks.push_back(1.0 + double(i % 17));
  for (const auto rule : {host::PatchThresholdRule::OtsuNoiseFloor, host::PatchThresholdRule::Otsu,
                          host::PatchThresholdRule::MedianMad}) {
    EdgeMapParams params;
    params.rule = rule;
    const host::PatchThresholds t = host::patch_thresholds(scores, peaks, params);
    const host::NoiseFloor floor = host::patch_noise_floor(scores, params.noise_k);
    EXPECT_EQ(t.tau, host::patch_threshold(scores, params));
    EXPECT_EQ(t.noise_floor.mode, floor.mode);
    EXPECT_EQ(t.noise_floor.spread, floor.spread);
    EXPECT_EQ(t.noise_floor.threshold, floor.threshold);
    EXPECT_GT(t.pixel_gate, 0.0);
  }
  const host::PatchThresholds none = host::patch_thresholds(std::vector<double>{0.0}, std::vector<double>{1.0}, {});
  EXPECT_EQ(none.tau, 0.0);
  EXPECT_EQ(none.pixel_gate, 0.0);
  EXPECT_THROW(host::patch_thresholds(scores, std::vector<double>{1.0}, {}), std::invalid_argument);
}

// The pixel gate is the median peak of the quiet background patches, those at or below the mode
// of log C and not edge patches: here 9 background patches at 1e-4 (peaks 1..9) and 2 above the
// mode (peaks 100), so the gate is the median of 1..9. Under Otsu with most patches structured the
// mode lies above tau and the quiet patches are those at or below tau instead.
TEST(EdgeMap, PixelGateIsTheMedianPeakOfTheQuietBackground) {
  std::vector<double> scores(9, 1e-4), peaks = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  scores.insert(scores.end(), {1e-2, 1.0, 0.0});
  peaks.insert(peaks.end(), {100.0, 100.0, 50.0});  // a zero score takes no part, whatever its peak
  EdgeMapParams params;
  EXPECT_DOUBLE_EQ(host::pixel_gate(scores, peaks, params), 5.0);
  params.pixel_k = 2.0;
  EXPECT_DOUBLE_EQ(host::pixel_gate(scores, peaks, params), 10.0);
  params.pixel_k = 0.0;
  EXPECT_EQ(host::pixel_gate(scores, peaks, params), 0.0);
  EdgeMapParams otsu;
  otsu.rule = host::PatchThresholdRule::Otsu;
  // 2 quiet patches (1e-6, peaks 1 and 3) and 9 structured ones at 1: tau splits them, the mode is 0.
  const std::vector<double> busy_scores = {1e-6, 1e-6, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  const std::vector<double> busy_peaks = {1, 3, 9, 9, 9, 9, 9, 9, 9, 9, 9};
  EXPECT_DOUBLE_EQ(host::pixel_gate(busy_scores, busy_peaks, otsu), 2.0);
  EXPECT_EQ(host::pixel_gate(std::vector<double>{0.0}, std::vector<double>{1.0}, otsu), 0.0);
  EXPECT_THROW(host::pixel_gate(scores, std::vector<double>{1.0}, otsu), std::invalid_argument);
}

// Pure shot noise (one event of either sign with probability 0.05 per pixel and window, the rate
// of the bench's noisy level, no edge): patches still cross tau (Otsu splits a single population
// too, and the cap does not bind), but a noise pixel needs a temporal difference above the peak of
// a typical quiet patch, which only a coincidence of events reaches. Measured: 2.1 % of the pixels
// marked, against 51 % without the gate.
TEST(EdgeMap, PureNoiseYieldsAlmostNoEdges) {
  const SensorSize size{160, 120};
  std::vector<std::vector<float>> maps(4, std::vector<float>(size_t{size.width} * size.height, 0.0f));
  std::mt19937_64 rng(5);
  std::bernoulli_distribution fires(0.05), positive(0.5);
  for (auto& m : maps)
    for (float& v : m)
      if (fires(rng)) v = positive(rng) ? 0.25f : -0.25f;
  const auto r = host::compute_edge_map(size, maps);
  EXPECT_GT(r.pixel_gate, 0.0);
  const double marked = double(r.post.support.count()) / double(size.width * size.height);
  EdgeMapParams no_gate;
  no_gate.pixel_k = 0.0;
  const auto ungated = host::compute_edge_map(size, maps, no_gate);
  const double marked_ungated = double(ungated.post.support.count()) / double(size.width * size.height);
  EXPECT_LT(marked, 0.03);
  EXPECT_GT(marked_ungated, 0.3);
}

// A faint edge (a tenth of the contrast, so a hundredth of the variance) beside a strong one in
// the same maps is found along its whole sweep: the log-domain tau keeps its patches, and the
// per-pixel ratio to sqrt(C) lifts it to the strong edge's level.
TEST(EdgeMap, FaintEdgeBesideAStrongOneIsFound) {
  MovingEdge strong, faint;
  strong.c0 = 20.0;
  strong.contrast = 2.0;
  strong.noise = 0.0;
  faint.c0 = 90.0;
  faint.contrast = 0.2;
  faint.noise = 0.02;
  const auto maps = superposed_maps(strong, faint);
  const auto r = host::compute_edge_map({strong.width, strong.height}, maps);
  double min_faint = 1.0, min_strong = 1.0;
  for (uint32_t y = 0; y < strong.height; ++y)
    for (uint32_t x = 0; x < strong.width; ++x) {
      if (faint.distance_from_sweep(x, y) == 0.0) min_faint = std::min(min_faint, r.map.at(x, y));
      if (strong.distance_from_sweep(x, y) == 0.0) min_strong = std::min(min_strong, r.map.at(x, y));
    }
  EXPECT_GT(min_strong, 0.2);
  EXPECT_GT(min_faint, 0.2);
}

// Scaling every event map by the same factor (another contrast threshold) leaves M unchanged up
// to float rounding of the scaled inputs (1e-6), with the same patch decisions and support.
TEST(EdgeMap, InvariantToAGlobalScaleOfE) {
  const MovingEdge edge;
  const auto maps = edge.maps();
  const auto base = host::compute_edge_map({edge.width, edge.height}, maps);
  for (float scale : {13.7f, 1e-3f}) {
    auto scaled = maps;
    for (auto& m : scaled)
      for (float& v : m) v *= scale;
    const auto r = host::compute_edge_map({edge.width, edge.height}, scaled);
    ASSERT_EQ(r.patches.size(), base.patches.size());
    for (size_t i = 0; i < r.patches.size(); ++i) EXPECT_EQ(r.patches[i].edge, base.patches[i].edge) << i;
    EXPECT_NEAR(r.tau / (double(scale) * scale), base.tau, 1e-5 * base.tau);
    EXPECT_EQ(r.post.support.values, base.post.support.values) << scale;
    for (size_t i = 0; i < r.map.pixels(); ++i) ASSERT_NEAR(r.map.values[i], base.map.values[i], 1e-6) << scale << " " << i;
  }
}

TEST(EdgeMap, WindowMajorOverloadMatches) {
  const MovingEdge edge;
  const auto maps = edge.maps();
  std::vector<float> flat;
  for (const auto& m : maps) flat.insert(flat.end(), m.begin(), m.end());
  const auto a = host::compute_edge_map({edge.width, edge.height}, maps);
  const auto b = host::compute_edge_map(SensorSize{edge.width, edge.height}, std::span<const float>(flat));
  EXPECT_EQ(a.map.values, b.map.values);
  expect_invalid([&] { host::compute_edge_map(SensorSize{edge.width, edge.height}, std::span<const float>(flat).first(flat.size() - 1)); },
                 "whole number");
}

// Closing in the post-processing bridges a gap between two kept pieces, and the bridge takes the
// strength of its ends.
TEST(EdgeMap, PostprocessClosesGapsAtNeighbourStrength) {
  host::ScalarMap raw(40, 20);
  for (uint32_t x = 2; x < 38; ++x)
    if (x != 20) raw.at(x, 10) = 1.0;
  // sigma_post = 0 keeps the gap empty before closing; a faint background pixel gives Otsu a split.
  raw.at(5, 2) = 0.01;
  const auto post = host::postprocess_edge_map(raw, 0.0, 1);
  EXPECT_EQ(post.kept.at(20, 10), 0);
  EXPECT_EQ(post.kept.at(5, 2), 0);
  EXPECT_EQ(post.support.at(20, 10), 1);
  EXPECT_EQ(post.map.at(20, 10), 1.0);
  EXPECT_EQ(post.support.count(), post.kept.count() + 1);
  // With the default smoothing the same input is one connected run along row 10.
  const auto smooth = host::postprocess_edge_map(raw, 1.0, 1);
  for (uint32_t x = 3; x < 37; ++x) EXPECT_GT(smooth.map.at(x, 10), 0.5) << x;
}

TEST(EdgeMap, DegenerateInputsAreRejectedClearly) {
  const MovingEdge edge;
  const SensorSize size{edge.width, edge.height};
  const auto maps = edge.maps();
  const std::vector<std::vector<float>> zeros(4, std::vector<float>(maps[0].size(), 0.0f));
  expect_invalid([&] { host::compute_edge_map(size, zeros); }, "all zero");
  EdgeMapParams one;
  one.windows = 1;
  expect_invalid([&] { host::compute_edge_map(size, std::span(maps).first(1), one); }, "T >= 2");
  expect_invalid([&] { host::compute_edge_map(size, std::span(maps).first(3)); }, "got 3 event maps");
  auto short_map = maps;
  short_map[2].pop_back();
  expect_invalid([&] { host::compute_edge_map(size, short_map); }, "event map 2 has");
  auto nan_map = maps;
  nan_map[1][7] = std::numeric_limits<float>::quiet_NaN();
  expect_invalid([&] { host::compute_edge_map(size, nan_map); }, "non-finite");
  EdgeMapParams big;
  big.patch_size = 97;
  expect_invalid([&] { host::compute_edge_map(size, maps, big); }, "exceeds the image");
  EdgeMapParams overlap;
  overlap.overlap = 1.0;
  expect_invalid([&] { host::compute_edge_map(size, maps, overlap); }, "overlap");
  expect_invalid([&] { host::compute_edge_map({0, 96}, maps); }, "size is zero");
  // Identical non-zero maps: no temporal change, so no edge, and no error.
  const std::vector<std::vector<float>> still(4, maps[0]);
  const auto r = host::compute_edge_map(size, still);
  EXPECT_EQ(r.edge_patches, 0u);
  EXPECT_EQ(r.post.support.count(), 0u);
  EXPECT_EQ(*std::max_element(r.map.values.begin(), r.map.values.end()), 0.0);
}

// The baselines on the same windows: counts mark the swept band (3 events a pixel in one window
// against mostly single noise events), smoothed |E| marks it and not the isolated noise.
TEST(EdgeMap, Baselines) {
  MovingEdge edge;
  const auto maps = edge.maps();
  std::vector<uint32_t> counts;
  for (const auto& m : maps)
    for (int polarity = 0; polarity < 2; ++polarity)
      for (float v : m) {
        const int n = int(std::lround(std::abs(v) / edge.contrast));
        counts.push_back((polarity == 0) == (v > 0) ? uint32_t(n) : 0u);
      }
  const auto a = host::event_count_baseline({edge.width, edge.height}, counts);
  const auto b = host::smoothed_abs_baseline({edge.width, edge.height}, maps, 1.0);
  size_t band = 0, band_marked = 0, off = 0, off_marked = 0;
  for (uint32_t y = 0; y < edge.height; ++y)
    for (uint32_t x = 0; x < edge.width; ++x) {
      const double dist = edge.distance_from_sweep(x, y);
      (dist == 0.0 ? band : off) += 1;
      (dist == 0.0 ? band_marked : off_marked) += a.mask.at(x, y);
      // Inside the band away from its sides and from the top and bottom rows, where the zero
      // padding of the blur takes up to half the value.
      const bool inner = edge.distance_from_sweep(x - 1, y) == 0.0 && edge.distance_from_sweep(x + 1, y) == 0.0;
      if (dist == 0.0 && inner && y > 0 && y + 1 < edge.height) { EXPECT_EQ(b.mask.at(x, y), 1) << x << "," << y; }
      if (dist > 4.0) { EXPECT_EQ(b.mask.at(x, y), 0) << x << "," << y; }
    }
  // A band pixel that shares its window with a noise event of the other sign counts 2, and a few
  // pixels far off see two noise events: hence rates, not exact masks, for the count baseline.
  EXPECT_GE(double(band_marked) / band, 0.97);
  EXPECT_LE(double(off_marked) / off, 0.005);
  expect_invalid([&] { host::event_count_baseline({edge.width, edge.height}, std::span(counts).first(5)); }, "whole number");
}

}  // namespace
}  // namespace e2egs::testing
