#include "engine/profiler.hpp"

#include <fmt/format.h>

namespace e2egs::engine {

void Profiler::add(const std::string& name, double ms) {
  auto [it, inserted] = passes_.try_emplace(name);
  if (inserted) {
    it->second.name = name;
    order_.push_back(name);
  }
  it->second.total_ms += ms;
  it->second.count += 1;
}

std::vector<Profiler::Pass> Profiler::passes() const {
  std::vector<Pass> out;
  for (const std::string& name : order_) out.push_back(passes_.at(name));
  return out;
}

double Profiler::total_ms(const std::string& name) const {
  auto it = passes_.find(name);
  return it == passes_.end() ? 0.0 : it->second.total_ms;
}

std::string Profiler::report() const {
  std::string out = fmt::format("{:<32} {:>8} {:>12} {:>12}\n", "GPU pass", "count", "total ms", "mean ms");
  for (const Pass& p : passes())
    out += fmt::format("{:<32} {:>8} {:>12.3f} {:>12.4f}\n", p.name, p.count, p.total_ms, p.mean_ms());
  return out;
}

}  // namespace e2egs::engine
