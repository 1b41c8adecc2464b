#pragma once
// Two simple edge detectors on the same event windows as the temporal-coherence edge map, the
// baselines of the edge-quality study:
//   (a) event count:  n(x) = sum over windows of (n+(x) + n-(x)), events of either polarity;
//   (b) smoothed |E|: a(x) = G_sigma * sum over windows of |E_t(x)|.
// Each is thresholded by Otsu over its non-zero pixels (most pixels see no event at all, and
// letting that mass of zeros into Otsu would only separate "some events" from "none"); when the
// non-zero values do not split, every non-zero pixel is kept. Otsu runs on the values themselves
// (BaselineThreshold::Otsu, the rule of the edge map's own per-pixel step) or on their logarithms
// (LogOtsu, the rule of its patch step): the quality study reports both, so that a comparison
// is not won or lost on the threshold's domain alone.

#include "host/edges/image_ops.hpp"
#include "host/events/event_stream.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

enum class BaselineThreshold {
  Otsu,     // on the non-zero values
  LogOtsu,  // on the logarithms of the non-zero values, mapped back by exp
};

struct BaselineEdgeMap {
  ScalarMap values;        // n(x) or a(x)
  double threshold = 0.0;  // Otsu over the non-zero values or their logs (0 when they do not split)
  BinaryMask mask;         // values > threshold
};

// `counts` in the layout of EventMaps::counts: [window][polarity (0 positive, 1 negative)][pixel].
// Throws std::invalid_argument for a zero size or a count that is not a whole number of windows.
BaselineEdgeMap event_count_baseline(SensorSize size, std::span<const uint32_t> counts,
                                     BaselineThreshold rule = BaselineThreshold::Otsu);

// `maps` E_1..E_T, each width * height. Throws std::invalid_argument for a zero size, no maps, a
// map of the wrong size or a bad sigma.
BaselineEdgeMap smoothed_abs_baseline(SensorSize size, std::span<const std::vector<float>> maps, double sigma = 1.0,
                                      BaselineThreshold rule = BaselineThreshold::Otsu);

}  // namespace e2egs::host
