#pragma once
// Synthetic event streams for the reader tests, and an exact comparison of two streams.

#include "host/events/event_stream.hpp"
#include "host/io/input_error.hpp"

#include <gtest/gtest.h>

#include <random>

namespace e2egs::testing {

// `n` random events on a width x height sensor, at whole microseconds from `start_us`, with
// repeated timestamps and gaps of several milliseconds (so ms_to_idx has empty entries).
inline host::EventStream random_events(size_t n, uint32_t seed, host::SensorSize sensor = {240, 180},
                                       int64_t start_us = 0) {
  std::mt19937 rng(seed);
  host::EventStream s;
  s.sensor = sensor;
  int64_t us = start_us;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t step = rng() % 16;
    us += step == 0 ? 0 : step == 1 ? 3000 + rng() % 5000 : rng() % 400;
    s.push_back(static_cast<double>(us) / 1e6, static_cast<uint16_t>(rng() % sensor.width),
                static_cast<uint16_t>(rng() % sensor.height), rng() % 2 ? int8_t{1} : int8_t{-1});
  }
  return s;
}

// Events [first, last) of `s`.
inline host::EventStream sub_stream(const host::EventStream& s, size_t first, size_t last) {
  host::EventStream out;
  out.sensor = s.sensor;
  for (size_t i = first; i < last; ++i) out.push_back(s.t[i], s.x[i], s.y[i], s.p[i]);
  return out;
}

inline void expect_same_events(const host::EventStream& a, const host::EventStream& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.sensor, b.sensor);
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.t[i], b.t[i]) << "event " << i;
    ASSERT_EQ(a.x[i], b.x[i]) << "event " << i;
    ASSERT_EQ(a.y[i], b.y[i]) << "event " << i;
    ASSERT_EQ(a.p[i], b.p[i]) << "event " << i;
  }
}

// Runs `read` and expects an InputError whose message holds every one of `parts`.
template <typename Read>
void expect_input_error(Read&& read, std::initializer_list<std::string> parts) {
  try {
    read();
    ADD_FAILURE() << "no error; expected one mentioning " << *parts.begin();
  } catch (const host::InputError& e) {
    for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

}  // namespace e2egs::testing
