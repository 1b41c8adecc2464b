#include "host/events/event_stream.hpp"

#include <algorithm>

namespace e2egs::host {

void EventStream::reserve(size_t n) {
  t.reserve(n);
  x.reserve(n);
  y.reserve(n);
  p.reserve(n);
}

void EventStream::push_back(double time, uint16_t column, uint16_t row, int8_t polarity) {
  t.push_back(time);
  x.push_back(column);
  y.push_back(row);
  p.push_back(polarity);
}

std::pair<size_t, size_t> EventStream::index_range(double t0, double t1) const {
  const auto first = std::lower_bound(t.begin(), t.end(), t0);
  const auto last = t1 <= t0 ? first : std::lower_bound(first, t.end(), t1);
  return {static_cast<size_t>(first - t.begin()), static_cast<size_t>(last - t.begin())};
}

}  // namespace e2egs::host
