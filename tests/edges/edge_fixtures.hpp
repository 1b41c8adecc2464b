#pragma once
// Synthetic inputs for the edge tests: event maps of a moving straight edge over sparse noise, and
// edge maps of drawn lines.

#include "host/edges/image_ops.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace e2egs::testing {

// T event maps of a straight edge with unit normal (cos phi, sin phi) sweeping `speed` px per
// window from offset c0: in window t, pixels with c0 + speed t <= n.x < c0 + speed (t + 1) get
// `contrast` * 3 (three threshold crossings), and every pixel independently gets one noise event
// of random sign with probability `noise`.
struct MovingEdge {
  uint32_t width = 128;
  uint32_t height = 96;
  double phi = 0.0;
  double c0 = 40.0;
  double speed = 3.0;
  double contrast = 0.2;
  double noise = 0.02;
  uint32_t windows = 4;
  uint64_t seed = 11;

  double offset(double x, double y) const { return std::cos(phi) * x + std::sin(phi) * y; }
  // Distance of pixel (x, y) along the normal from the band the edge sweeps over all windows,
  // offsets [c0, end): 0 inside, and beyond the far side measured from end - 1, the last offset
  // a pixel centre inside can have for an axis-aligned edge.
  double distance_from_sweep(double x, double y) const {
    const double o = offset(x, y);
    const double end = c0 + speed * windows;
    return o < c0 ? c0 - o : (o >= end ? o - end + 1.0 : 0.0);
  }
  std::vector<std::vector<float>> maps() const {
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution fires(noise), positive(0.5);
    std::vector<std::vector<float>> out(windows, std::vector<float>(size_t{width} * height, 0.0f));
    for (uint32_t t = 0; t < windows; ++t)
      for (uint32_t y = 0; y < height; ++y)
        for (uint32_t x = 0; x < width; ++x) {
          float& e = out[t][size_t{y} * width + x];
          const double o = offset(x, y);
          if (o >= c0 + speed * t && o < c0 + speed * (t + 1)) e += float(3 * contrast);
          if (fires(rng)) e += positive(rng) ? float(contrast) : float(-contrast);
        }
    return out;
  }
};

// An edge map with 1 on pixels within half a pixel of the segment a -> b and 0 elsewhere.
// The event maps of two moving edges seen together (their maps summed, window by window).
inline std::vector<std::vector<float>> superposed_maps(const MovingEdge& a, const MovingEdge& b) {
  auto maps = a.maps();
  const auto other = b.maps();
  for (size_t t = 0; t < maps.size(); ++t)
    for (size_t i = 0; i < maps[t].size(); ++i) maps[t][i] += other[t][i];
  return maps;
}

inline void draw_segment(host::ScalarMap& map, Eigen::Vector2d a, Eigen::Vector2d b) {
  const Eigen::Vector2d d = b - a;
  for (uint32_t y = 0; y < map.height; ++y)
    for (uint32_t x = 0; x < map.width; ++x) {
      const Eigen::Vector2d p(x, y);
      const double s = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      if ((p - (a + s * d)).norm() < 0.5) map.at(x, y) = 1.0;
    }
}

}  // namespace e2egs::testing
