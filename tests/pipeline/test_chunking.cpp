// Chunk boundaries and random event windows.

#include "host/pipeline/chunking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace e2egs::testing {
namespace {

using host::pipeline::chunk_boundaries;

TEST(Chunking, FixedDurationChunksCoverTheSpan) {
  const auto b = chunk_boundaries(1.0, 2.0, 0.3);
  ASSERT_EQ(b.size(), 4u);  // 1.0 1.3 1.6 2.0: the 0.1 s remainder joins the last chunk
  EXPECT_DOUBLE_EQ(b[1], 1.3);
  EXPECT_DOUBLE_EQ(b.back(), 2.0);
  EXPECT_EQ(chunk_boundaries(0.0, 1.0, 5.0).size(), 2u);
  EXPECT_THROW(chunk_boundaries(1.0, 1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(chunk_boundaries(0.0, 1.0, 0.0), std::invalid_argument);
}

TEST(Chunking, ReferenceTimesPlaceTheBoundaries) {
  const std::vector<double> gt{-1.0, 0.05, 0.1, 0.1, 0.2, 3.0};
  const auto b = chunk_boundaries(0.0, 0.25, 0.0, gt);
  EXPECT_EQ(b, (std::vector<double>{0.0, 0.05, 0.1, 0.2, 0.25}));
}

TEST(Chunking, CountIsTheNumberOfChunksTheBoundariesMake) {
  using host::pipeline::chunk_count;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> begin(-5.0, 5.0), length(1e-3, 3.0), log_duration(-6.0, 0.5);
  for (int trial = 0; trial < 2000; ++trial) {
    const double t0 = begin(rng), t1 = t0 + length(rng), duration = std::pow(10.0, log_duration(rng));
    if ((t1 - t0) / duration > 2e5) continue;  // the boundaries themselves are built below
    EXPECT_EQ(chunk_count(t0, t1, duration), chunk_boundaries(t0, t1, duration).size() - 1)
        << t0 << " " << t1 << " " << duration;
  }
  // Spans that are whole multiples of the duration, where rounding decides the last chunk.
  for (int n = 1; n <= 200; ++n)
    for (double duration : {0.05, 0.1, 1.0 / 3.0, 0.001}) {
      const double t1 = 0.5 + n * duration;
      EXPECT_EQ(chunk_count(0.5, t1, duration), chunk_boundaries(0.5, t1, duration).size() - 1) << n << " " << duration;
    }
  const std::vector<double> gt{-1.0, 0.05, 0.1, 0.1, 0.2, 3.0};
  EXPECT_EQ(chunk_count(0.0, 0.25, 0.0, gt), chunk_boundaries(0.0, 0.25, 0.0, gt).size() - 1);
  // A duration far below the span is counted, not built.
  EXPECT_EQ(chunk_count(0.0, 0.45, 1e-9), 450000000u);  // starts at k / 1e9 s for k < 449999999.5
  EXPECT_GE(chunk_count(0.0, 1e6, 1e-300), size_t(1e15));
  EXPECT_THROW(chunk_count(1.0, 1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(chunk_count(0.0, 1.0, -0.1), std::invalid_argument);
  EXPECT_THROW(chunk_count(0.0, 1.0, 0.0), std::invalid_argument);
}

host::EventStream stream(size_t n, double duration) {
  host::EventStream s;
  s.sensor = {4, 4};
  for (size_t k = 0; k < n; ++k) s.push_back(duration * double(k) / double(n), 1, 1, 1);
  return s;
}

TEST(Chunking, CountWindowsHoldTheirEventsInsideTheSpan) {
  const auto events = stream(10000, 1.0);
  std::mt19937_64 rng(1);
  host::pipeline::WindowSampling s;
  s.by_count = true;
  s.events_min = 100, s.events_max = 300;
  for (int k = 0; k < 200; ++k) {
    const auto w = host::pipeline::sample_window(events, 0.2, 0.4, s, rng);
    ASSERT_TRUE(w);
    const uint32_t n = w->events.end - w->events.begin;
    EXPECT_GE(n, 100u);
    EXPECT_LE(n, 300u);
    EXPECT_GE(w->t0, 0.2);
    EXPECT_LT(w->t1, 0.4);
    EXPECT_LT(w->t0, w->t1);
  }
  s.events_min = 5000, s.events_max = 9000;  // more than the span holds: the whole span
  const auto all = host::pipeline::sample_window(events, 0.2, 0.4, s, rng);
  EXPECT_EQ(all->events.end - all->events.begin, 2000u);
  EXPECT_FALSE(host::pipeline::sample_window(events, 2.0, 3.0, s, rng));
}

TEST(Chunking, TimeWindowsHaveTheirLength) {
  const auto events = stream(10000, 1.0);
  std::mt19937_64 rng(2);
  host::pipeline::WindowSampling s;
  s.by_count = false;
  s.dt_min = 0.01, s.dt_max = 0.03;
  for (int k = 0; k < 200; ++k) {
    const auto w = host::pipeline::sample_window(events, 0.5, 0.6, s, rng);
    ASSERT_TRUE(w);
    EXPECT_GE(w->t1 - w->t0, 0.01 - 1e-12);
    EXPECT_LE(w->t1 - w->t0, 0.03 + 1e-12);
    EXPECT_GE(w->t0, 0.5);
    EXPECT_LE(w->t1, 0.6 + 1e-12);
    const auto [b, e] = events.index_range(w->t0, w->t1);
    EXPECT_EQ(w->events.begin, b);
    EXPECT_EQ(w->events.end, e);
  }
}

TEST(Chunking, WindowsEndFromTheGivenTimeAndStillCoverTheSpansStart) {
  const auto events = stream(10000, 1.0);  // event k at k / 10000 s
  host::pipeline::WindowSampling count;
  count.by_count = true;
  count.events_min = 100, count.events_max = 1500;
  host::pipeline::WindowSampling time;
  time.by_count = false;
  time.dt_min = 0.01, time.dt_max = 0.15;
  std::mt19937_64 rng(3);
  bool reached_back = false;
  for (int k = 0; k < 300; ++k) {
    const auto c = host::pipeline::sample_window(events, 0.2, 0.4, count, rng, 0.3);
    ASSERT_TRUE(c);
    EXPECT_GE(c->events.begin, 2000u);
    EXPECT_LE(c->events.end, 4000u);
    EXPECT_GE(c->events.end - 1, 3000u) << "the last event is before end_from";
    EXPECT_GE(c->t1, 0.3);
    reached_back = reached_back || c->t0 < 0.3 - 0.01;
    const auto t = host::pipeline::sample_window(events, 0.2, 0.4, time, rng, 0.3);
    ASSERT_TRUE(t);
    EXPECT_GE(t->t0, 0.2);
    EXPECT_GE(t->t1, 0.3 - 1e-12);
    EXPECT_LE(t->t1, 0.4 + 1e-12);
    EXPECT_GE(t->t1 - t->t0, 0.01 - 1e-12);
  }
  EXPECT_TRUE(reached_back) << "no window started before end_from";
  // Nothing from end_from on: no window; end_from at or before the span's start: unconstrained,
  // the same draws as without it.
  EXPECT_FALSE(host::pipeline::sample_window(events, 0.2, 0.4, count, rng, 0.4));
  EXPECT_FALSE(host::pipeline::sample_window(events, 0.2, 0.4, time, rng, 0.5));
  std::mt19937_64 a(4), b(4);
  for (int k = 0; k < 50; ++k) {
    const auto x = host::pipeline::sample_window(events, 0.2, 0.4, count, a, 0.1);
    const auto y = host::pipeline::sample_window(events, 0.2, 0.4, count, b);
    EXPECT_EQ(x->events.begin, y->events.begin);
    EXPECT_EQ(x->events.end, y->events.end);
  }
}

}  // namespace
}  // namespace e2egs::testing
