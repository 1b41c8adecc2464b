#pragma once
// Time chunks of a reconstruction and the random event windows its iterations train on.
//
// Chunks: consecutive spans between boundary times; the trajectory has one knot per boundary.
// Windows: each iteration draws `per_iteration` windows inside a span of chunks, either by time
// (length uniform in [dt_min, dt_max] seconds) or by event count (uniform in
// [events_min, events_max] events), start uniform over the span; a span shorter than the minimum
// gives one window covering all of it.

#include "host/events/event_stream.hpp"
#include "host/gpu/event_maps.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <vector>

namespace e2egs::host::pipeline {

// Boundaries t_0 < t_1 < ... < t_n covering [t_begin, t_end]: every `duration` seconds from
// t_begin (the last chunk may be shorter, down to half a chunk, then it joins its predecessor),
// or, when duration is 0 and `reference_times` is not empty, at those times inside the span
// (ground-truth poses; t_begin and t_end added when missing). Throws std::invalid_argument when
// no chunk results (empty span, duration < 0, duration 0 without reference times).
std::vector<double> chunk_boundaries(double t_begin, double t_end, double duration,
                                     std::span<const double> reference_times = {});

// How many chunks chunk_boundaries returns (its size - 1) for the same arguments, without building
// them, so that a duration far below the span can be refused before billions of boundaries are
// allocated; the same exceptions.
size_t chunk_count(double t_begin, double t_end, double duration, std::span<const double> reference_times = {});

struct WindowSampling {
  bool by_count = true;
  double dt_min = 0.005, dt_max = 0.02;
  uint32_t events_min = 80000, events_max = 400000;
};

struct SampledWindow {
  IndexWindow events;   // indices into the stream
  double t0 = 0, t1 = 0;  // the window's times, t0 < t1
};

// One window inside [span_t0, span_t1) that ends at or after `end_from` (its last event, or t1 in
// mode "time"; end_from <= span_t0: anywhere); nullopt when the span holds fewer than 2 events or
// none from end_from on.
std::optional<SampledWindow> sample_window(const EventStream& events, double span_t0, double span_t1,
                                           const WindowSampling& sampling, std::mt19937_64& rng,
                                           double end_from = -std::numeric_limits<double>::infinity());

}  // namespace e2egs::host::pipeline
