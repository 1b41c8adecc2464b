#pragma once
// Per-pass GPU times from timestamp queries, summed by pass name over every batch that records
// with this profiler. Printed by the CLI's --profile and by the benchmarks.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace e2egs::engine {

class Profiler {
 public:
  struct Pass {
    std::string name;
    double total_ms = 0.0;
    uint64_t count = 0;
    double mean_ms() const { return count ? total_ms / static_cast<double>(count) : 0.0; }
  };

  void add(const std::string& name, double ms);
  void clear() { passes_.clear(); order_.clear(); }
  // Passes in first-recorded order.
  std::vector<Pass> passes() const;
  double total_ms(const std::string& name) const;
  std::string report() const;

 private:
  std::map<std::string, Pass> passes_;
  std::vector<std::string> order_;
};

}  // namespace e2egs::engine
