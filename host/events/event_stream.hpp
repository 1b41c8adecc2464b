#pragma once
// A time-ordered stream of events from one sensor, held on the host as structure of arrays.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace e2egs::host {

struct SensorSize {
  uint32_t width = 0;
  uint32_t height = 0;
  bool operator==(const SensorSize&) const = default;
};

// A time window [t0, t1) in seconds.
struct TimeWindow {
  double t0 = 0;
  double t1 = 0;
};

struct EventStream {
  SensorSize sensor;
  std::vector<double> t;    // seconds, non-decreasing
  std::vector<uint16_t> x;  // column, < sensor.width
  std::vector<uint16_t> y;  // row, < sensor.height
  std::vector<int8_t> p;    // +1 brightness increase, -1 decrease

  size_t size() const noexcept { return t.size(); }
  bool empty() const noexcept { return t.empty(); }
  void reserve(size_t n);
  void push_back(double time, uint16_t column, uint16_t row, int8_t polarity);

  // Index range [first, last) of the events with t0 <= t < t1.
  std::pair<size_t, size_t> index_range(double t0, double t1) const;
};

}  // namespace e2egs::host
