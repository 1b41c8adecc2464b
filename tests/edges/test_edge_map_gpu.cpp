// The GPU edge map (host/gpu/edge_maps.hpp) against the double-precision reference
// host::compute_edge_map, under the validation layer, with every output pre-filled with garbage.

#include "host/edges/edge_map.hpp"
#include "engine/profiler.hpp"
#include "host/gpu/edge_maps.hpp"
#include "tests/edges/edge_fixtures.hpp"
#include "tests/gpu_test.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace e2egs::testing {
namespace {

using host::EdgeMapParams;
using host::PatchThresholdRule;

std::vector<float> flatten(const std::vector<std::vector<float>>& maps) {
  std::vector<float> out;
  for (const auto& m : maps) out.insert(out.end(), m.begin(), m.end());
  return out;
}

// Sparse random maps: each pixel of each window fires with probability `density`, +-1..3 events.
std::vector<std::vector<float>> sparse_maps(uint32_t w, uint32_t h, uint32_t windows, double density, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution fires(density);
  std::uniform_int_distribution<int> count(-3, 3);
  std::vector<std::vector<float>> out(windows, std::vector<float>(size_t{w} * h, 0.0f));
  for (auto& m : out)
    for (float& v : m)
      if (fires(rng)) v = 0.2f * float(count(rng));
  return out;
}

class EdgeMapGpu : public GpuTest {
 protected:
  struct Run {
    host::EdgeMapResult gpu;
    std::vector<float> device_scores, device_raw, device_map;
    std::vector<uint32_t> device_support;
  };

  Run run_gpu(host::SensorSize size, const std::vector<std::vector<float>>& maps, const EdgeMapParams& params) {
    const std::vector<float> flat = flatten(maps);
    engine::Buffer input = engine::device_buffer<float>(context(), flat.size(), "test event maps");
    engine::upload(context(), input, flat);
    host::EdgeMapBuffers buffers(context(), size, params);
    for (const engine::Buffer* b : {&buffers.rows, &buffers.blurred, &buffers.diffs, &buffers.scores, &buffers.raw,
                                    &buffers.smoothed, &buffers.kept, &buffers.mask, &buffers.support, &buffers.map,
                                    &buffers.peak_raw, &buffers.peak_map, &buffers.flags})
      fill_garbage(context(), *b);
    host::EdgeMapKernels kernels(pipelines());
    Run r{kernels.compute(engine::BufferRange(input), buffers), {}, {}, {}, {}};
    r.device_scores = engine::download<float>(context(), buffers.scores, buffers.patch_count());
    r.device_raw = engine::download<float>(context(), buffers.raw, buffers.pixels());
    r.device_map = engine::download<float>(context(), buffers.map, buffers.pixels());
    r.device_support = engine::download<uint32_t>(context(), buffers.support, buffers.pixels());
    return r;
  }

  // Runs both and compares every field; returns the reference for case-specific checks.
  host::EdgeMapResult compare(host::SensorSize size, const std::vector<std::vector<float>>& maps,
                              const EdgeMapParams& params) {
    const host::EdgeMapResult ref = host::compute_edge_map(size, std::span(maps), params);
    const Run run = run_gpu(size, maps, params);
    const host::EdgeMapResult& gpu = run.gpu;
    EXPECT_EQ(gpu.stride, ref.stride);
    EXPECT_EQ(gpu.patch_columns, ref.patch_columns);
    EXPECT_EQ(gpu.patch_rows, ref.patch_rows);
    EXPECT_NEAR(gpu.tau, ref.tau, 1e-4 * std::fabs(ref.tau) + 1e-12);
    EXPECT_NEAR(gpu.pixel_gate, ref.pixel_gate, 1e-4 * ref.pixel_gate + 1e-12);
    EXPECT_EQ(gpu.edge_patches, ref.edge_patches);
    EXPECT_EQ(gpu.patches.size(), ref.patches.size());
    size_t bad = 0;
    for (size_t i = 0; i < std::min(gpu.patches.size(), ref.patches.size()); ++i) {
      const host::EdgePatch& g = gpu.patches[i];
      const host::EdgePatch& c = ref.patches[i];
      const bool ok = g.x == c.x && g.y == c.y && g.edge == c.edge &&
                      std::fabs(g.score - c.score) <= 1e-4 * std::fabs(c.score) + 1e-7 &&
                      std::fabs(g.peak - c.peak) <= 1e-5 * c.peak + 1e-7 &&
                      double(run.device_scores[i]) == g.score;
      if (!ok && bad++ < 5)
        ADD_FAILURE() << "patch " << i << " (" << c.x << ", " << c.y << "): GPU " << g.score << " edge " << g.edge
                      << " vs CPU " << c.score << " edge " << c.edge << " (tau " << ref.tau << ")";
    }
    EXPECT_EQ(bad, 0u);
    EXPECT_NEAR(gpu.post.threshold, ref.post.threshold, 1e-4 * std::fabs(ref.post.threshold) + 1e-12);
    EXPECT_EQ(gpu.post.kept.values, ref.post.kept.values);
    EXPECT_EQ(gpu.post.support.values, ref.post.support.values);
    size_t bad_pixels = 0;
    for (size_t i = 0; i < ref.raw.pixels(); ++i) {
      const bool ok = std::fabs(gpu.raw.values[i] - ref.raw.values[i]) <= 1e-4 &&
                      std::fabs(gpu.post.smoothed.values[i] - ref.post.smoothed.values[i]) <= 1e-4 &&
                      std::fabs(gpu.map.values[i] - ref.map.values[i]) <= 1e-4 &&
                      double(run.device_raw[i]) == gpu.raw.values[i] && double(run.device_map[i]) == gpu.map.values[i] &&
                      run.device_support[i] == gpu.post.support.values[i];
      if (!ok && bad_pixels++ < 5)
        ADD_FAILURE() << "pixel " << i % size.width << ", " << i / size.width << ": raw " << gpu.raw.values[i]
                      << " vs " << ref.raw.values[i] << ", M " << gpu.map.values[i] << " vs " << ref.map.values[i];
    }
    EXPECT_EQ(bad_pixels, 0u);
    return ref;
  }
};

struct EdgeCase {
  std::string name;
  uint32_t width, height, patch, windows;
  double overlap;
  PatchThresholdRule rule;
  bool moving_edge;  // else sparse random maps
  double phi;
  uint64_t seed;
};

class EdgeMapGpuCases : public EdgeMapGpu, public ::testing::WithParamInterface<EdgeCase> {};

TEST_P(EdgeMapGpuCases, MatchesReference) {
  const EdgeCase& c = GetParam();
  EdgeMapParams params;
  params.windows = c.windows;
  params.patch_size = c.patch;
  params.overlap = c.overlap;
  params.rule = c.rule;
  params.mad_k = 0.5;  // few patches: a 3-sigma rule would mark none in the small cases
  std::vector<std::vector<float>> maps;
  if (c.moving_edge) {
    MovingEdge edge;
    edge.width = c.width;
    edge.height = c.height;
    edge.phi = c.phi;
    edge.c0 = 0.35 * std::min(c.width, c.height);
    edge.windows = c.windows;
    edge.seed = c.seed;
    maps = edge.maps();
  } else {
    maps = sparse_maps(c.width, c.height, c.windows, 0.05, c.seed);
  }
  const host::EdgeMapResult ref = compare({c.width, c.height}, maps, params);
  // Guards against vacuous agreement: the cases must exercise edge patches and closing.
  EXPECT_GT(ref.edge_patches, 0u);
  EXPECT_LT(ref.edge_patches, ref.patches.size());
  EXPECT_GT(ref.post.support.count(), 0u);
}

INSTANTIATE_TEST_SUITE_P(
    EdgeMapGpuInputs, EdgeMapGpuCases,
    ::testing::Values(EdgeCase{"edge0_128x96_p16", 128, 96, 16, 4, 0.5, PatchThresholdRule::Otsu, true, 0.0, 1},
                      EdgeCase{"edge06_61x47_p8_rho0_T2", 61, 47, 8, 2, 0.0, PatchThresholdRule::Otsu, true, 0.6, 2},
                      EdgeCase{"edge12_61x47_p16_mad", 61, 47, 16, 4, 0.5, PatchThresholdRule::MedianMad, true, 1.2, 3},
                      EdgeCase{"edge23_346x260_p16", 346, 260, 16, 4, 0.5, PatchThresholdRule::Otsu, true, 2.3, 4},
                      EdgeCase{"edge08_61x47_p8_mad_T4", 61, 47, 8, 4, 0.5, PatchThresholdRule::MedianMad, true, 0.8, 5},
                      EdgeCase{"sparse_100x80_p8", 100, 80, 8, 4, 0.5, PatchThresholdRule::Otsu, false, 0.0, 6},
                      EdgeCase{"edge0_128x96_p16_floor", 128, 96, 16, 4, 0.5, PatchThresholdRule::OtsuNoiseFloor, true,
                               0.0, 8},
                      EdgeCase{"edge23_346x260_p16_floor", 346, 260, 16, 4, 0.5, PatchThresholdRule::OtsuNoiseFloor,
                               true, 2.3, 9},
                      EdgeCase{"sparse_100x80_p8_floor", 100, 80, 8, 4, 0.5, PatchThresholdRule::OtsuNoiseFloor, false,
                               0.0, 10},
                      EdgeCase{"sparse_61x47_p16_rho0_mad_T2", 61, 47, 16, 2, 0.0, PatchThresholdRule::MedianMad, false,
                               0.0, 7}),
    [](const ::testing::TestParamInfo<EdgeCase>& param_info) { return param_info.param.name; });

TEST_F(EdgeMapGpu, OtherBlurAndClosingSettingsMatchReference) {
  MovingEdge edge;
  edge.width = 64;
  edge.height = 57;
  edge.phi = 0.3;
  edge.c0 = 20;
  edge.windows = 3;
  EdgeMapParams params;
  params.windows = 3;
  params.patch_size = 8;
  params.sigma = 0.0;  // one tap: no blur
  params.sigma_post = 1.6;
  params.closing_radius = 2;
  const host::EdgeMapResult ref = compare({edge.width, edge.height}, edge.maps(), params);
  EXPECT_GT(ref.edge_patches, 0u);
}

// Two edges a decade apart in contrast (two decades in patch score): the log-domain tau and the
// per-pixel ratio to sqrt(C) over a wide dynamic range, in float on the GPU.
TEST_F(EdgeMapGpu, FaintBesideStrongEdgeMatchesReference) {
  MovingEdge strong, faint;
  strong.width = faint.width = 150;
  strong.height = faint.height = 90;
  strong.c0 = 25.0;
  strong.contrast = 2.0;
  strong.noise = 0.0;
  faint.c0 = 100.0;
  faint.phi = 0.4;
  faint.contrast = 0.2;
  faint.noise = 0.03;
  const auto maps = superposed_maps(strong, faint);
  const host::EdgeMapResult ref = compare({strong.width, strong.height}, maps, {});
  EXPECT_GT(ref.edge_patches, 0u);
}

TEST_F(EdgeMapGpu, AllEqualMapsGiveZeroMap) {
  std::vector<std::vector<float>> maps(4, sparse_maps(61, 47, 1, 0.1, 9)[0]);
  const host::EdgeMapResult ref = compare({61, 47}, maps, {});
  const Run run = run_gpu({61, 47}, maps, {});
  EXPECT_EQ(run.gpu.edge_patches, 0u);
  for (size_t i = 0; i < run.device_map.size(); ++i) {
    ASSERT_EQ(run.device_map[i], 0.0f) << i;
    ASSERT_EQ(run.device_raw[i], 0.0f) << i;
  }
  EXPECT_EQ(ref.edge_patches, 0u);
}

TEST_F(EdgeMapGpu, RejectsBadParametersLikeTheReference) {
  const host::SensorSize size{40, 30};
  const std::vector<std::vector<float>> maps = sparse_maps(40, 30, 4, 0.1, 1);
  auto bad = [&](auto&& change) {
    EdgeMapParams p;
    change(p);
    std::vector<std::vector<float>> m(maps.begin(), maps.begin() + std::min<size_t>(maps.size(), p.windows));
    EXPECT_THROW(host::compute_edge_map(size, std::span(m), p), std::invalid_argument);
    EXPECT_THROW((void)host::EdgeMapBuffers(context(), size, p), std::invalid_argument);
  };
  bad([](EdgeMapParams& p) { p.windows = 1; });
  bad([](EdgeMapParams& p) { p.patch_size = 0; });
  bad([](EdgeMapParams& p) { p.patch_size = 31; });
  bad([](EdgeMapParams& p) { p.overlap = 1.0; });
  bad([](EdgeMapParams& p) { p.overlap = -0.1; });
  bad([](EdgeMapParams& p) { p.sigma = -1.0; });
  bad([](EdgeMapParams& p) { p.sigma_post = std::numeric_limits<double>::quiet_NaN(); });
  bad([](EdgeMapParams& p) { p.mad_k = std::numeric_limits<double>::infinity(); });
  bad([](EdgeMapParams& p) { p.noise_k = -1.0; });
  bad([](EdgeMapParams& p) { p.pixel_k = std::numeric_limits<double>::quiet_NaN(); });
  EXPECT_THROW((void)host::EdgeMapBuffers(context(), {0, 30}, {}), std::invalid_argument);

  // An input range that is not exactly T maps.
  host::EdgeMapBuffers buffers(context(), size, {});
  engine::Buffer input = engine::device_buffer<float>(context(), 5 * buffers.pixels(), "test maps");
  host::EdgeMapKernels kernels(pipelines());
  EXPECT_THROW(kernels.compute(engine::BufferRange(input), buffers), std::invalid_argument);
}

TEST_F(EdgeMapGpu, RejectsNonFiniteAndAllZeroInput) {
  const host::SensorSize size{61, 47};
  for (float poison : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity()}) {
    std::vector<std::vector<float>> maps = sparse_maps(61, 47, 4, 0.05, 3);
    maps[2][47 * 30 + 11] = poison;
    EXPECT_THROW(host::compute_edge_map(size, std::span(maps), {}), std::invalid_argument);
    EXPECT_THROW(run_gpu(size, maps, {}), std::invalid_argument) << poison;
  }
  const std::vector<std::vector<float>> zeros(4, std::vector<float>(61 * 47, 0.0f));
  EXPECT_THROW(host::compute_edge_map(size, std::span(zeros), {}), std::invalid_argument);
  EXPECT_THROW(run_gpu(size, zeros, {}), std::invalid_argument);
}

}  // namespace
}  // namespace e2egs::testing
