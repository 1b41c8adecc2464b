#include "engine/primitives/reduce.hpp"
#include "tests/gpu_test.hpp"

#include <bit>
#include <cmath>
#include <limits>

namespace e2egs::testing {
namespace {

uint32_t gpu_reduce(engine::Context& context, engine::PipelineCache& pipelines, engine::ReduceOp op,
                    const std::vector<uint32_t>& bits) {
  const uint32_t n = static_cast<uint32_t>(bits.size());
  engine::Reduce reduce(pipelines);
  engine::Reduce::Scratch scratch(context);
  engine::Buffer input = engine::device_buffer<uint32_t>(context, n, "reduce test input");
  engine::Buffer result = engine::device_buffer<uint32_t>(context, 1, "reduce test result");
  engine::upload(context, input, bits);
  fill_garbage(context, result, 0x12345678u);
  engine::CommandBatch batch(context);
  reduce.record(batch, op, input, n, result, scratch);
  batch.submit_and_wait();
  return engine::download<uint32_t>(context, result, 1)[0];
}

std::vector<uint32_t> as_bits(const std::vector<float>& v) {
  std::vector<uint32_t> out;
  for (float f : v) out.push_back(std::bit_cast<uint32_t>(f));
  return out;
}

std::vector<float> random_floats(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> dist(0.5f, 3.0f);
  std::vector<float> v(n);
  for (auto& x : v) x = dist(rng);
  return v;
}

class ReduceTest : public GpuTest, public ::testing::WithParamInterface<uint32_t> {};

TEST_P(ReduceTest, FloatSumWithinRoundingOfDoubleSum) {
  const auto v = random_floats(GetParam(), GetParam());
  double sum = 0, magnitude = 0;
  for (float x : v) {
    sum += x;
    magnitude += std::fabs(x);
  }
  const float gpu = std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumFloat, as_bits(v)));
  // A float32 tree sum errs by at most ~log2(n) * eps * sum|x|; 1e-5 relative to sum|x| is generous.
  EXPECT_NEAR(gpu, sum, 1e-5 * magnitude + 1e-30);
}

TEST_P(ReduceTest, FloatMaxExact) {
  const auto v = random_floats(GetParam(), GetParam() + 1);
  const float expected = *std::max_element(v.begin(), v.end());
  EXPECT_EQ(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::MaxFloat, as_bits(v))), expected);
}

TEST_P(ReduceTest, UintSumExactModulo2To32) {
  const auto v = random_u32(GetParam(), GetParam() + 2);
  uint32_t expected = 0;
  for (uint32_t x : v) expected += x;
  EXPECT_EQ(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumUint, v), expected);
}

TEST_P(ReduceTest, UintMaxExact) {
  const auto v = random_u32(GetParam(), GetParam() + 3, 1u << 30);
  EXPECT_EQ(gpu_reduce(context(), pipelines(), engine::ReduceOp::MaxUint, v), *std::max_element(v.begin(), v.end()));
}

INSTANTIATE_TEST_SUITE_P(Sizes, ReduceTest, ::testing::Values(1u, 7u, 4095u, 4096u, 4097u, 1000003u, 16u << 20));

TEST_F(GpuTest, ReduceOfNothingIsTheIdentity) {
  EXPECT_EQ(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumFloat, {})), 0.0f);
  EXPECT_EQ(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::MaxFloat, {})),
            -std::numeric_limits<float>::infinity());
  EXPECT_EQ(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumUint, {}), 0u);
}

TEST_F(GpuTest, ReduceFloatNanAndInfPropagate) {
  for (uint32_t n : {5u, 100000u}) {
    auto v = random_floats(n, 5);
    v[n / 2] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_TRUE(std::isnan(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumFloat, as_bits(v)))));
    EXPECT_TRUE(std::isnan(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::MaxFloat, as_bits(v)))));
    v[n / 2] = std::numeric_limits<float>::infinity();
    EXPECT_EQ(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::SumFloat, as_bits(v))),
              std::numeric_limits<float>::infinity());
    EXPECT_EQ(std::bit_cast<float>(gpu_reduce(context(), pipelines(), engine::ReduceOp::MaxFloat, as_bits(v))),
              std::numeric_limits<float>::infinity());
  }
}

}  // namespace
}  // namespace e2egs::testing
