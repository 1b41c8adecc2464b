#include "tests/gpu_test.hpp"

#include <cstdlib>
#include <memory>
#include <string>

namespace e2egs::testing {
namespace {
bool validation_requested() {
  const char* v = std::getenv("E2EGS_TEST_VALIDATION");
  return !(v && std::string(v) == "0");
}
}  // namespace

engine::Context& gpu_context() {
  static std::unique_ptr<engine::Context> context = [] {
    engine::ContextOptions options;
    options.validation = validation_requested();
    if (const char* device = std::getenv("E2EGS_TEST_DEVICE")) options.device = device;
    return std::make_unique<engine::Context>(options);
  }();
  return *context;
}

engine::PipelineCache& gpu_pipelines() {
  static engine::PipelineCache cache(gpu_context());
  return cache;
}

void GpuTest::SetUp() { context().validation_log().take(); }

void GpuTest::TearDown() {
  const auto messages = context().validation_log().take();
  std::string all;
  for (const auto& m : messages) all += m + "\n";
  EXPECT_TRUE(messages.empty()) << "the Vulkan validation layer reported:\n" << all;
}

void fill_garbage(const engine::Context& context, const engine::Buffer& buffer, uint32_t pattern) {
  engine::CommandBatch batch(context);
  batch.fill(engine::BufferRange(buffer), pattern);
  batch.submit_and_wait();
}

std::vector<uint32_t> random_u32(size_t n, uint32_t seed, uint32_t max_inclusive) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<uint32_t> dist(0, max_inclusive);
  std::vector<uint32_t> v(n);
  for (auto& x : v) x = dist(rng);
  return v;
}

}  // namespace e2egs::testing
