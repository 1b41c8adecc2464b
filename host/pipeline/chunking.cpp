#include "host/pipeline/chunking.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace e2egs::host::pipeline {

namespace {

void check_chunking(double t_begin, double t_end, double duration, std::span<const double> reference_times) {
  if (!(t_end > t_begin)) throw std::invalid_argument(fmt::format("empty time span [{}, {}]", t_begin, t_end));
  if (!(duration >= 0)) throw std::invalid_argument(fmt::format("chunk duration {} must be >= 0", duration));
  if (duration == 0 && reference_times.empty())
    throw std::invalid_argument("chunk.duration = 0 needs ground-truth timestamps to place the chunks");
}

}  // namespace

size_t chunk_count(double t_begin, double t_end, double duration, std::span<const double> reference_times) {
  check_chunking(t_begin, t_end, duration, reference_times);
  if (duration > 0) {
    // chunk_boundaries starts a chunk at t_begin + k duration while that is before t_end - duration / 2; the
    // condition falls with k, so the estimate from the quotient needs at most a step or two either way.
    const auto starts = [&](double k) { return t_begin + duration * k < t_end - 0.5 * duration; };
    const double estimate = std::ceil((t_end - 0.5 * duration - t_begin) / duration);
    constexpr double kLargest = 1e15;  // far past any run, and exact in a double
    if (!(estimate < kLargest)) return static_cast<size_t>(kLargest);
    double k = std::max(0.0, estimate);
    while (k > 0 && !starts(k - 1)) k -= 1;
    while (starts(k)) k += 1;
    return std::max<size_t>(1, static_cast<size_t>(k));
  }
  size_t inside = 0;
  double last = t_begin;
  for (double t : reference_times)
    if (t > last && t < t_end) ++inside, last = t;
  return inside + 1;
}

std::vector<double> chunk_boundaries(double t_begin, double t_end, double duration,
                                     std::span<const double> reference_times) {
  std::vector<double> b;
  b.reserve(chunk_count(t_begin, t_end, duration, reference_times) + 1);
  if (duration > 0) {
    for (double t = t_begin; t < t_end - 0.5 * duration; t = t_begin + duration * double(b.size())) b.push_back(t);
    if (b.empty()) b.push_back(t_begin);
    b.push_back(t_end);
    return b;
  }
  b.push_back(t_begin);
  for (double t : reference_times)
    if (t > b.back() && t < t_end) b.push_back(t);
  b.push_back(t_end);
  return b;
}

std::optional<SampledWindow> sample_window(const EventStream& events, double span_t0, double span_t1,
                                           const WindowSampling& sampling, std::mt19937_64& rng, double end_from) {
  const auto [first, last] = events.index_range(span_t0, span_t1);
  if (last - first < 2) return std::nullopt;
  const bool constrained = end_from > span_t0;
  SampledWindow w;
  if (sampling.by_count) {
    // The window's last event is at index begin + n - 1 >= last_from.
    const size_t last_from = constrained ? events.index_range(end_from, span_t1).first : first;
    if (last_from >= last) return std::nullopt;
    const size_t available = last - first;
    const size_t lo = std::min<size_t>(std::max<uint32_t>(2, sampling.events_min), available);
    const size_t hi = std::min<size_t>(std::max<size_t>(lo, sampling.events_max), available);
    const size_t n = std::uniform_int_distribution<size_t>(lo, hi)(rng);
    const size_t earliest = std::max(first, last_from + 1 >= n ? last_from + 1 - n : first);
    const size_t begin = earliest + std::uniform_int_distribution<size_t>(0, last - n - earliest)(rng);
    w.events = {static_cast<uint32_t>(begin), static_cast<uint32_t>(begin + n)};
    w.t0 = events.t[begin];
    w.t1 = events.t[begin + n - 1];
    if (!(w.t1 > w.t0)) w.t1 = std::nextafter(w.t0, span_t1);  // a burst of equal timestamps
  } else {
    if (constrained && end_from >= span_t1) return std::nullopt;
    const double span = span_t1 - span_t0;
    const double lo = std::min(sampling.dt_min, span), hi = std::min(std::max(sampling.dt_max, lo), span);
    const double dt = std::uniform_real_distribution<double>(lo, hi)(rng);
    if (constrained) {
      const double earliest = std::max(span_t0, end_from - dt);
      w.t0 = earliest + std::uniform_real_distribution<double>(0.0, std::max(0.0, span_t1 - dt - earliest))(rng);
    } else {
      w.t0 = span_t0 + std::uniform_real_distribution<double>(0.0, span - dt)(rng);
    }
    w.t1 = w.t0 + dt;
    const auto [b, e] = events.index_range(w.t0, w.t1);
    w.events = {static_cast<uint32_t>(b), static_cast<uint32_t>(e)};
  }
  return w;
}

}  // namespace e2egs::host::pipeline
