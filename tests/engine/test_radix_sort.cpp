#include "engine/primitives/radix_sort.hpp"
#include "tests/gpu_test.hpp"

#include <algorithm>
#include <numeric>
#include <tuple>

namespace e2egs::testing {
namespace {

struct Pairs {
  std::vector<uint32_t> keys, values;
};

// The oracle: std::stable_sort of (key, original index) by the low `bits` bits of the key.
Pairs reference_sort(const std::vector<uint32_t>& keys, const std::vector<uint32_t>& values, uint32_t bits) {
  const uint32_t mask = bits == 32 ? 0xFFFFFFFFu : (1u << bits) - 1u;
  std::vector<uint32_t> order(keys.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return (keys[a] & mask) < (keys[b] & mask); });
  Pairs out;
  for (uint32_t i : order) {
    out.keys.push_back(keys[i]);
    out.values.push_back(values[i]);
  }
  return out;
}

enum class SortPath { Auto, Tiled };

// Sorts the first n elements of buffers that hold kGuard more, which must come back untouched.
constexpr uint32_t kGuard = 7;
constexpr uint32_t kGuardValue = 0xDEADBEEFu;

Pairs gpu_sort(engine::Context& context, engine::PipelineCache& pipelines, const std::vector<uint32_t>& keys,
               const std::vector<uint32_t>& values, uint32_t bits, SortPath path = SortPath::Auto) {
  const uint32_t n = static_cast<uint32_t>(keys.size());
  engine::RadixSort sort(pipelines);
  engine::RadixSort::Scratch scratch(context, n);
  engine::Buffer k = engine::device_buffer<uint32_t>(context, n + kGuard, "sort test keys");
  engine::Buffer v = engine::device_buffer<uint32_t>(context, n + kGuard, "sort test values");
  std::vector<uint32_t> guarded_keys = keys, guarded_values = values;
  guarded_keys.resize(n + kGuard, kGuardValue);
  guarded_values.resize(n + kGuard, kGuardValue);
  engine::upload(context, k, guarded_keys);
  engine::upload(context, v, guarded_values);
  engine::CommandBatch batch(context);
  if (path == SortPath::Tiled)
    sort.record_tiled(batch, k, v, n, bits, scratch);
  else
    sort.record(batch, k, v, n, bits, scratch);
  batch.submit_and_wait();
  Pairs out{engine::download<uint32_t>(context, k, n + kGuard), engine::download<uint32_t>(context, v, n + kGuard)};
  for (uint32_t i = n; i < n + kGuard; ++i) {
    EXPECT_EQ(out.keys[i], kGuardValue) << "key past the end, index " << i;
    EXPECT_EQ(out.values[i], kGuardValue) << "value past the end, index " << i;
  }
  out.keys.resize(n);
  out.values.resize(n);
  return out;
}

class RadixSortTest : public GpuTest,
                      public ::testing::WithParamInterface<std::tuple<uint32_t, uint32_t, SortPath>> {};

TEST_P(RadixSortTest, StableAndEqualToStdStableSort) {
  const auto [n, bits, path] = GetParam();
  // Few distinct keys in the sorted bits, so that stability is exercised; bits above `bits` are
  // random and must travel with their key untouched.
  auto keys = random_u32(n, n * 31 + bits);
  const uint32_t mask = bits == 32 ? 0xFFFFFFFFu : (1u << bits) - 1u;
  const auto low = random_u32(n, n + bits, std::min<uint32_t>(mask, 50u));
  for (uint32_t i = 0; i < n; ++i) keys[i] = (i % 3 == 0) ? keys[i] : ((keys[i] & ~mask) | low[i]);
  std::vector<uint32_t> values(n);
  std::iota(values.begin(), values.end(), 0u);
  const Pairs expected = reference_sort(keys, values, bits);
  const Pairs actual = gpu_sort(context(), pipelines(), keys, values, bits, path);
  EXPECT_EQ(actual.keys, expected.keys);
  EXPECT_EQ(actual.values, expected.values);
}

// record() sorts up to RadixSort::small_sort_limit() pairs (16384 on CPU devices, 2048 elsewhere)
// in one workgroup and more over tiles; record_tiled() always over tiles.
INSTANTIATE_TEST_SUITE_P(SizesAndKeyBits, RadixSortTest,
                         ::testing::Combine(::testing::Values(2u, 100u, 2047u, 2048u, 2049u, 5000u, 16384u, 16385u,
                                                              50001u, 1u << 20),
                                            ::testing::Values(1u, 4u, 13u, 16u, 32u),
                                            ::testing::Values(SortPath::Auto)));
INSTANTIATE_TEST_SUITE_P(TiledPathSizesAndKeyBits, RadixSortTest,
                         ::testing::Combine(::testing::Values(2u, 2049u, 5000u, 16384u),
                                            ::testing::Values(1u, 4u, 13u, 32u),
                                            ::testing::Values(SortPath::Tiled)));

TEST_F(GpuTest, RadixSortTestSizesStraddleTheSmallSortLimit) {
  const engine::RadixSort sort(pipelines());
  EXPECT_EQ(sort.small_sort_limit(), context().info().type == VK_PHYSICAL_DEVICE_TYPE_CPU ? 16384u : 2048u);
}

TEST_F(GpuTest, RadixSortSixteenMillionPairs) {
  const uint32_t n = 16u << 20;
  const auto keys = random_u32(n, 99);
  std::vector<uint32_t> values(n);
  std::iota(values.begin(), values.end(), 0u);
  const Pairs expected = reference_sort(keys, values, 32);
  const Pairs actual = gpu_sort(context(), pipelines(), keys, values, 32);
  EXPECT_TRUE(actual.keys == expected.keys);
  EXPECT_TRUE(actual.values == expected.values);
}

TEST_F(GpuTest, RadixSortRejectsBadKeyBits) {
  engine::RadixSort sort(pipelines());
  engine::RadixSort::Scratch scratch(context(), 8);
  engine::Buffer k = engine::device_buffer<uint32_t>(context(), 8, "keys");
  engine::CommandBatch batch(context());
  EXPECT_THROW(sort.record(batch, k, k, 8, 0, scratch), engine::EngineError);
  EXPECT_THROW(sort.record(batch, k, k, 8, 33, scratch), engine::EngineError);
  EXPECT_THROW(sort.record(batch, k, k, 9, 32, scratch), engine::EngineError);
}

}  // namespace
}  // namespace e2egs::testing
