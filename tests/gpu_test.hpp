#pragma once
// Shared fixture for tests that run kernels: one Context per test process, under the Vulkan
// validation layer (set E2EGS_TEST_VALIDATION=0 to run without it), and a check after every test
// that the layer reported nothing.

#include "engine/buffer.hpp"
#include "engine/commands.hpp"
#include "engine/context.hpp"
#include "engine/error.hpp"
#include "engine/pipeline.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace e2egs::testing {

engine::Context& gpu_context();
engine::PipelineCache& gpu_pipelines();

class GpuTest : public ::testing::Test {
 protected:
  engine::Context& context() { return gpu_context(); }
  engine::PipelineCache& pipelines() { return gpu_pipelines(); }
  void SetUp() override;
  void TearDown() override;
};

// Fills a whole device buffer with a bit pattern that no kernel writes by accident
// (0xFFFFFFFF: a NaN as float, UINT32_MAX as uint), so that untouched outputs show.
inline constexpr uint32_t kGarbage = 0xFFFFFFFFu;
void fill_garbage(const engine::Context& context, const engine::Buffer& buffer, uint32_t pattern = kGarbage);

std::vector<uint32_t> random_u32(size_t n, uint32_t seed, uint32_t max_inclusive = UINT32_MAX);

}  // namespace e2egs::testing
