#pragma once
// Repeated timing for `e2egs bench`: medians of GPU time (timestamp queries) and wall time.

#include "engine/commands.hpp"
#include "engine/profiler.hpp"

#include <algorithm>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace e2egs::tools {

struct Timing {
  double gpu_ms = 0;   // median GPU time of the recorded work
  double wall_ms = 0;  // median wall time of record + submit + wait
};

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Runs `record` inside one named pass, `repeats` times after one warm-up run (which compiles the
// shaders), and returns the medians.
inline Timing time_batches(const engine::Context& context, int repeats,
                           const std::function<void(engine::CommandBatch&)>& record) {
  engine::Profiler profiler;
  engine::CommandBatch batch(context, &profiler);
  std::vector<double> gpu, wall;
  for (int r = -1; r < repeats; ++r) {
    profiler.clear();
    const auto start = std::chrono::steady_clock::now();
    {
      engine::PassScope pass(batch, "work");
      record(batch);
    }
    batch.submit_and_wait();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (r < 0) continue;
    wall.push_back(ms);
    gpu.push_back(profiler.total_ms("work"));
  }
  return {median(gpu), median(wall)};
}

}  // namespace e2egs::tools
