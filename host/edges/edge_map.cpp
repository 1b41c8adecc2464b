#include "host/edges/edge_map.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace e2egs::host {

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("edge map: " + what); }

void check_params(SensorSize size, size_t map_count, const EdgeMapParams& params) {
  if (size.width == 0 || size.height == 0) fail("image size is zero");
  if (params.windows < 2) fail("needs T >= 2 event maps (params.windows = " + std::to_string(params.windows) + ")");
  if (map_count != params.windows)
    fail("got " + std::to_string(map_count) + " event maps, params.windows = " + std::to_string(params.windows));
  if (params.patch_size == 0) fail("patch size is 0");
  if (params.patch_size > size.width || params.patch_size > size.height)
    fail("patch size " + std::to_string(params.patch_size) + " exceeds the image " + std::to_string(size.width) +
         "x" + std::to_string(size.height));
  if (!(params.overlap >= 0.0 && params.overlap < 1.0))
    fail("overlap must lie in [0, 1), got " + std::to_string(params.overlap));
  for (double s : {params.sigma, params.sigma_post, params.mad_k, params.noise_k, params.pixel_k})
    if (!std::isfinite(s) || s < 0.0) fail("sigma, sigma_post, mad_k, noise_k and pixel_k must be finite and >= 0");
}

double population_variance(const ScalarMap& d, uint32_t x0, uint32_t y0, uint32_t p) {
  double sum = 0.0;
  for (uint32_t y = y0; y < y0 + p; ++y)
    for (uint32_t x = x0; x < x0 + p; ++x) sum += d.at(x, y);
  const double n = double(p) * p;
  const double mean = sum / n;
  double sq = 0.0;  // two passes: no cancellation, this is the reference
  for (uint32_t y = y0; y < y0 + p; ++y)
    for (uint32_t x = x0; x < x0 + p; ++x) sq += (d.at(x, y) - mean) * (d.at(x, y) - mean);
  return sq / n;
}

void normalise_to_max(ScalarMap& m) {
  const double peak = m.values.empty() ? 0.0 : *std::max_element(m.values.begin(), m.values.end());
  if (peak > 0.0)
    for (double& v : m.values) v /= peak;
}

EdgeMapResult compute(SensorSize size, const std::vector<std::span<const float>>& maps, const EdgeMapParams& params) {
  check_params(size, maps.size(), params);
  const size_t pixels = size_t{size.width} * size.height;
  bool any_nonzero = false;
  for (size_t t = 0; t < maps.size(); ++t) {
    if (maps[t].size() != pixels)
      fail("event map " + std::to_string(t) + " has " + std::to_string(maps[t].size()) + " values, expected " +
           std::to_string(size.width) + "x" + std::to_string(size.height) + " = " + std::to_string(pixels));
    for (float v : maps[t]) {
      if (!std::isfinite(v)) fail("event map " + std::to_string(t) + " holds a non-finite value");
      any_nonzero = any_nonzero || v != 0.0f;
    }
  }
  if (!any_nonzero) fail("every event map is all zero (no events in the windows)");

  // Steps 1-2: blurred maps and their absolute temporal differences.
  std::vector<ScalarMap> blurred;
  for (const auto& m : maps) {
    ScalarMap e(size.width, size.height);
    std::copy(m.begin(), m.end(), e.values.begin());
    blurred.push_back(gaussian_blur(e, params.sigma));
  }
  std::vector<ScalarMap> diffs;
  for (size_t t = 1; t < blurred.size(); ++t) {
    ScalarMap d(size.width, size.height);
    for (size_t i = 0; i < pixels; ++i) d.values[i] = std::abs(blurred[t].values[i] - blurred[t - 1].values[i]);
    diffs.push_back(std::move(d));
  }

  // R = max_t D_t, for the patch peaks (step 3) and the refinement (step 5).
  ScalarMap response(size.width, size.height);
  for (const ScalarMap& d : diffs)
    for (size_t i = 0; i < pixels; ++i) response.values[i] = std::max(response.values[i], d.values[i]);

  // Step 3: patch scores, and each patch's peak R.
  EdgeMapResult r;
  r.size = size;
  r.patch_size = params.patch_size;
  r.stride = patch_stride(params.patch_size, params.overlap);
  const std::vector<uint32_t> xs = patch_origins(size.width, r.patch_size, r.stride);
  const std::vector<uint32_t> ys = patch_origins(size.height, r.patch_size, r.stride);
  r.patch_columns = static_cast<uint32_t>(xs.size());
  r.patch_rows = static_cast<uint32_t>(ys.size());
  std::vector<double> scores, peaks;
  for (uint32_t y : ys)
    for (uint32_t x : xs) {
      double c = 0.0, peak = 0.0;
      for (const ScalarMap& d : diffs) c = std::max(c, population_variance(d, x, y, r.patch_size));
      for (uint32_t j = y; j < y + r.patch_size; ++j)
        for (uint32_t i = x; i < x + r.patch_size; ++i) peak = std::max(peak, response.at(i, j));
      r.patches.push_back({x, y, c, peak, false});
      scores.push_back(c);
      peaks.push_back(peak);
    }

  // Step 4, and the pixel gate of step 5 from the same background.
  const PatchThresholds thresholds = patch_thresholds(scores, peaks, params);
  r.tau = thresholds.tau;
  r.noise_floor = thresholds.noise_floor;
  r.pixel_gate = thresholds.pixel_gate;

  // Step 5: R where it exceeds the gate (else 0), then the largest R / sqrt(C) over the edge
  // patches covering each pixel.
  for (double& v : response.values)
    if (!(v > r.pixel_gate)) v = 0.0;
  r.raw = ScalarMap(size.width, size.height);
  for (EdgePatch& patch : r.patches) {
    patch.edge = patch.score > r.tau;
    if (!patch.edge) continue;
    ++r.edge_patches;
    const double scale = std::sqrt(patch.score);
    for (uint32_t y = patch.y; y < patch.y + r.patch_size; ++y)
      for (uint32_t x = patch.x; x < patch.x + r.patch_size; ++x)
        r.raw.at(x, y) = std::max(r.raw.at(x, y), response.at(x, y) / scale);
  }
  normalise_to_max(r.raw);

  // Step 6.
  r.post = postprocess_edge_map(r.raw, params.sigma_post, params.closing_radius);
  r.map = r.post.map;
  return r;
}

}  // namespace

namespace {

std::vector<double> positive_logs(std::span<const double> scores) {
  std::vector<double> logs;
  for (double c : scores)
    if (c > 0.0) logs.push_back(std::log(c));
  return logs;
}

NoiseFloor noise_floor_of_logs(std::span<const double> logs, double k) {
  NoiseFloor f;
  f.mode = half_sample_mode(logs);
  std::vector<double> below;  // never empty: the mode is a mean of sample values, so >= the least
  for (double l : logs)
    if (l <= f.mode) below.push_back(f.mode - l);
  f.spread = 1.4826 * median(below);
  f.threshold = std::exp(f.mode + k * f.spread);
  return f;
}

// tau from the logs and their noise floor (the floor's mode is used by OtsuNoiseFloor only).
double threshold_of_logs(std::span<const double> scores, std::span<const double> logs, const NoiseFloor& floor,
                         const EdgeMapParams& params) {
  if (params.rule == PatchThresholdRule::MedianMad) return std::exp(median_mad_threshold(logs, params.mad_k));
  const std::optional<double> split = otsu_threshold(logs);
  // No split: the largest score itself (exp of its log may round below it).
  const double otsu = split ? std::exp(*split) : *std::max_element(scores.begin(), scores.end());
  if (params.rule == PatchThresholdRule::Otsu) return otsu;
  return std::min(std::max(otsu, std::exp(floor.mode)), floor.threshold);
}

double gate_of(std::span<const double> scores, std::span<const double> peaks, double mode, double tau,
               const EdgeMapParams& params) {
  if (params.pixel_k == 0.0) return 0.0;
  // Quiet background: not an edge patch (the background lies below tau by definition: where a rule
  // put tau under the mode, Otsu or median + k MAD with most patches structured, the mode is not
  // the background's) and at or below the mode.
  std::vector<double> quiet;
  for (size_t i = 0; i < scores.size(); ++i)
    if (scores[i] > 0.0 && !(scores[i] > tau) && std::log(scores[i]) <= mode) quiet.push_back(peaks[i]);
  if (quiet.empty()) return 0.0;
  return params.pixel_k * median(quiet);
}

}  // namespace

PatchThresholds patch_thresholds(std::span<const double> scores, std::span<const double> peaks,
                                 const EdgeMapParams& params) {
  if (scores.size() != peaks.size()) throw std::invalid_argument("pixel_gate: one peak per patch score");
  const std::vector<double> logs = positive_logs(scores);
  if (logs.empty()) return {};
  PatchThresholds t;
  t.noise_floor = noise_floor_of_logs(logs, params.noise_k);
  t.tau = threshold_of_logs(scores, logs, t.noise_floor, params);
  t.pixel_gate = gate_of(scores, peaks, t.noise_floor.mode, t.tau, params);
  return t;
}

NoiseFloor patch_noise_floor(std::span<const double> scores, double k) {
  const std::vector<double> logs = positive_logs(scores);
  if (logs.empty()) return {};
  return noise_floor_of_logs(logs, k);
}

double patch_threshold(std::span<const double> scores, const EdgeMapParams& params) {
  const std::vector<double> logs = positive_logs(scores);
  if (logs.empty()) return 0.0;
  return threshold_of_logs(scores, logs, noise_floor_of_logs(logs, params.noise_k), params);
}

double pixel_gate(std::span<const double> scores, std::span<const double> peaks, const EdgeMapParams& params) {
  return patch_thresholds(scores, peaks, params).pixel_gate;
}

uint32_t patch_stride(uint32_t patch_size, double overlap) {
  return static_cast<uint32_t>(std::max<long>(1, std::lround(patch_size * (1.0 - overlap))));
}

std::vector<uint32_t> patch_origins(uint32_t extent, uint32_t patch_size, uint32_t stride) {
  if (patch_size == 0 || patch_size > extent || stride == 0)
    throw std::invalid_argument("patch_origins: needs 1 <= patch size <= extent and stride >= 1");
  std::vector<uint32_t> origins;
  for (uint32_t o = 0; o + patch_size <= extent; o += stride) origins.push_back(o);
  if (origins.back() + patch_size < extent) origins.push_back(extent - patch_size);
  return origins;
}

EdgePostprocess postprocess_edge_map(const ScalarMap& raw, double sigma_post, uint32_t closing_radius) {
  EdgePostprocess out;
  out.smoothed = gaussian_blur(raw, sigma_post);
  std::vector<double> nonzero;
  for (double v : out.smoothed.values)
    if (v > 0.0) nonzero.push_back(v);
  out.threshold = otsu_threshold(nonzero).value_or(0.0);

  out.kept = BinaryMask(raw.width, raw.height);
  ScalarMap kept_values(raw.width, raw.height);
  for (size_t i = 0; i < raw.pixels(); ++i)
    if (out.smoothed.values[i] > out.threshold) {
      out.kept.values[i] = 1;
      kept_values.values[i] = out.smoothed.values[i];
    }
  out.support = close(out.kept, closing_radius);

  out.map = kept_values;
  const int r = static_cast<int>(closing_radius);
  for (uint32_t y = 0; y < raw.height; ++y)
    for (uint32_t x = 0; x < raw.width; ++x) {
      if (!out.support.at(x, y) || out.kept.at(x, y)) continue;
      double best = 0.0;  // a pixel closing added: strongest kept neighbour
      for (int j = std::max(0, int(y) - r); j <= std::min(int(raw.height) - 1, int(y) + r); ++j)
        for (int i = std::max(0, int(x) - r); i <= std::min(int(raw.width) - 1, int(x) + r); ++i)
          best = std::max(best, kept_values.at(uint32_t(i), uint32_t(j)));
      out.map.at(x, y) = best;
    }
  normalise_to_max(out.map);
  return out;
}

EdgeMapResult compute_edge_map(SensorSize size, std::span<const std::vector<float>> maps, const EdgeMapParams& params) {
  std::vector<std::span<const float>> views(maps.begin(), maps.end());
  return compute(size, views, params);
}

EdgeMapResult compute_edge_map(SensorSize size, std::span<const float> maps_window_major,
                               const EdgeMapParams& params) {
  const size_t pixels = size_t{size.width} * size.height;
  if (pixels == 0) fail("image size is zero");
  if (maps_window_major.size() % pixels != 0)
    fail(std::to_string(maps_window_major.size()) + " values are not a whole number of " + std::to_string(size.width) +
         "x" + std::to_string(size.height) + " maps");
  std::vector<std::span<const float>> views;
  for (size_t o = 0; o < maps_window_major.size(); o += pixels) views.push_back(maps_window_major.subspan(o, pixels));
  return compute(size, views, params);
}

}  // namespace e2egs::host
