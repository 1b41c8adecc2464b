#include "host/edges/edge_quality.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace e2egs::host {

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("edge ground truth: " + what); }

bool valid_depth(float d) { return std::isfinite(d) && d > 0.0f; }

void mark_depth_edges(uint32_t w, uint32_t h, std::span<const float> depth, double jump, BinaryMask& out) {
  auto check = [&](size_t a, size_t b) {
    const float da = depth[a], db = depth[b];
    if (!valid_depth(da) || !valid_depth(db)) return;
    if (std::abs(double(da) - db) > jump * std::min(double(da), double(db))) out.values[a] = out.values[b] = 1;
  };
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const size_t i = size_t{y} * w + x;
      if (x + 1 < w) check(i, i + 1);
      if (y + 1 < h) check(i, i + w);
    }
}

void mark_gradient_edges(uint32_t w, uint32_t h, std::span<const float> intensity, const EdgeGroundTruthParams& p,
                         BinaryMask& out) {
  std::vector<double> L(intensity.size());
  for (size_t i = 0; i < L.size(); ++i) {
    if (!std::isfinite(intensity[i]) || intensity[i] < 0.0f) fail("intensity must be finite and >= 0");
    L[i] = std::log(p.log_epsilon + intensity[i]);
  }
  auto at = [&](int x, int y) {  // replicated border
    x = std::clamp(x, 0, int(w) - 1);
    y = std::clamp(y, 0, int(h) - 1);
    return L[size_t(y) * w + x];
  };
  for (int y = 0; y < int(h); ++y)
    for (int x = 0; x < int(w); ++x) {
      const double gx = (at(x + 1, y - 1) + 2 * at(x + 1, y) + at(x + 1, y + 1) - at(x - 1, y - 1) - 2 * at(x - 1, y) -
                         at(x - 1, y + 1)) / 8.0;
      const double gy = (at(x - 1, y + 1) + 2 * at(x, y + 1) + at(x + 1, y + 1) - at(x - 1, y - 1) - 2 * at(x, y - 1) -
                         at(x + 1, y - 1)) / 8.0;
      if (std::hypot(gx, gy) > p.log_gradient) out.at(uint32_t(x), uint32_t(y)) = 1;
    }
}

size_t count_overlap(const BinaryMask& a, const BinaryMask& b) {
  size_t n = 0;
  for (size_t i = 0; i < a.pixels(); ++i) n += (a.values[i] && b.values[i]) ? 1 : 0;
  return n;
}

}  // namespace

BinaryMask ground_truth_edges(uint32_t width, uint32_t height, std::span<const float> depth,
                              std::span<const float> intensity, const EdgeGroundTruthParams& params) {
  const size_t pixels = size_t{width} * height;
  if (pixels == 0) fail("image size is zero");
  if (depth.empty() && intensity.empty()) fail("needs a depth map, an intensity image or both");
  if (!depth.empty() && depth.size() != pixels)
    fail("depth has " + std::to_string(depth.size()) + " values, expected " + std::to_string(pixels));
  if (!intensity.empty() && intensity.size() != pixels)
    fail("intensity has " + std::to_string(intensity.size()) + " values, expected " + std::to_string(pixels));
  if (!(params.depth_jump > 0.0) || !(params.log_gradient > 0.0) || !(params.log_epsilon > 0.0))
    fail("depth_jump, log_gradient and log_epsilon must be > 0");
  BinaryMask out(width, height);
  if (!depth.empty()) mark_depth_edges(width, height, depth, params.depth_jump, out);
  if (!intensity.empty()) mark_gradient_edges(width, height, intensity, params, out);
  return out;
}

EdgeScores score_edges(const BinaryMask& predicted, const BinaryMask& truth, uint32_t tolerance) {
  if (predicted.width != truth.width || predicted.height != truth.height)
    throw std::invalid_argument("score_edges: masks differ in size");
  EdgeScores s;
  s.predicted = predicted.count();
  s.ground_truth = truth.count();
  s.correct_predicted = count_overlap(predicted, dilate(truth, tolerance));
  s.recalled_ground_truth = count_overlap(truth, dilate(predicted, tolerance));
  s.precision = s.predicted == 0 ? 1.0 : double(s.correct_predicted) / s.predicted;
  s.recall = s.ground_truth == 0 ? 1.0 : double(s.recalled_ground_truth) / s.ground_truth;
  s.f1 = s.precision + s.recall == 0.0 ? 0.0 : 2.0 * s.precision * s.recall / (s.precision + s.recall);
  return s;
}

}  // namespace e2egs::host
