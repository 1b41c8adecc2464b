#include "host/edges/edge_baselines.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace e2egs::host {

namespace {

BaselineEdgeMap threshold_nonzero(ScalarMap values, BaselineThreshold rule) {
  BaselineEdgeMap out;
  const bool log_domain = rule == BaselineThreshold::LogOtsu;
  std::vector<double> nonzero;
  for (double v : values.values)
    if (v > 0.0) nonzero.push_back(log_domain ? std::log(v) : v);
  const std::optional<double> split = otsu_threshold(nonzero);
  out.threshold = !split ? 0.0 : log_domain ? std::exp(*split) : *split;
  out.mask = BinaryMask(values.width, values.height);
  for (size_t i = 0; i < values.pixels(); ++i) out.mask.values[i] = values.values[i] > out.threshold ? 1 : 0;
  out.values = std::move(values);
  return out;
}

}  // namespace

BaselineEdgeMap event_count_baseline(SensorSize size, std::span<const uint32_t> counts, BaselineThreshold rule) {
  const size_t pixels = size_t{size.width} * size.height;
  if (pixels == 0) throw std::invalid_argument("event count baseline: image size is zero");
  if (counts.empty() || counts.size() % (2 * pixels) != 0)
    throw std::invalid_argument("event count baseline: " + std::to_string(counts.size()) +
                                " counts are not a whole number of windows of 2 x " + std::to_string(pixels));
  ScalarMap n(size.width, size.height);
  for (size_t o = 0; o < counts.size(); o += pixels)  // positive and negative planes alike
    for (size_t i = 0; i < pixels; ++i) n.values[i] += counts[o + i];
  return threshold_nonzero(std::move(n), rule);
}

BaselineEdgeMap smoothed_abs_baseline(SensorSize size, std::span<const std::vector<float>> maps, double sigma,
                                      BaselineThreshold rule) {
  const size_t pixels = size_t{size.width} * size.height;
  if (pixels == 0) throw std::invalid_argument("smoothed |E| baseline: image size is zero");
  if (maps.empty()) throw std::invalid_argument("smoothed |E| baseline: no event maps");
  ScalarMap a(size.width, size.height);
  for (size_t t = 0; t < maps.size(); ++t) {
    if (maps[t].size() != pixels)
      throw std::invalid_argument("smoothed |E| baseline: event map " + std::to_string(t) + " has " +
                                  std::to_string(maps[t].size()) + " values, expected " + std::to_string(pixels));
    for (size_t i = 0; i < pixels; ++i) a.values[i] += std::abs(double(maps[t][i]));
  }
  return threshold_nonzero(gaussian_blur(a, sigma), rule);
}

}  // namespace e2egs::host
