#include "engine/primitives/scan.hpp"
#include "tests/gpu_test.hpp"

#include <numeric>

namespace e2egs::testing {
namespace {

class ScanTest : public GpuTest, public ::testing::WithParamInterface<uint32_t> {};

std::vector<uint32_t> reference_exclusive_scan(const std::vector<uint32_t>& in) {
  std::vector<uint32_t> out(in.size());
  std::exclusive_scan(in.begin(), in.end(), out.begin(), uint32_t{0});
  return out;
}

std::vector<uint32_t> gpu_scan(engine::Context& context, engine::PipelineCache& pipelines,
                               const std::vector<uint32_t>& in, bool in_place) {
  const uint32_t n = static_cast<uint32_t>(in.size());
  engine::Scan scan(pipelines);
  engine::Scan::Scratch scratch(context, n);
  engine::Buffer input = engine::device_buffer<uint32_t>(context, n, "scan test input");
  engine::Buffer output = engine::device_buffer<uint32_t>(context, n + 16, "scan test output");
  engine::upload(context, input, in);
  fill_garbage(context, output);
  engine::CommandBatch batch(context);
  const engine::Buffer& out = in_place ? input : output;
  scan.record(batch, input, out, n, scratch);
  batch.submit_and_wait();
  auto result = engine::download<uint32_t>(context, out, in_place ? n : n + 16);
  if (!in_place) {
    // Nothing past the end may be written.
    for (size_t i = n; i < n + 16; ++i) EXPECT_EQ(result[i], kGarbage) << "written past the end at " << i;
    result.resize(n);
  }
  return result;
}

TEST_P(ScanTest, MatchesStdExclusiveScan) {
  const uint32_t n = GetParam();
  const auto in = random_u32(n, n, 1000);
  EXPECT_EQ(gpu_scan(context(), pipelines(), in, false), reference_exclusive_scan(in));
}

TEST_P(ScanTest, InPlaceMatches) {
  const uint32_t n = GetParam();
  const auto in = random_u32(n, n + 1, 7);
  EXPECT_EQ(gpu_scan(context(), pipelines(), in, true), reference_exclusive_scan(in));
}

TEST_P(ScanTest, WrapsModulo2To32LikeUint32) {
  const uint32_t n = GetParam();
  const auto in = random_u32(n, n + 2);  // full-range values overflow immediately
  EXPECT_EQ(gpu_scan(context(), pipelines(), in, false), reference_exclusive_scan(in));
}

// Sizes around the block (2048) and two-level (2048^2) boundaries.
INSTANTIATE_TEST_SUITE_P(Sizes, ScanTest,
                         ::testing::Values(1u, 2u, 255u, 2047u, 2048u, 2049u, 4096u, 4097u, 100003u,
                                           2048u * 2048u, 2048u * 2048u + 5u));

TEST_F(GpuTest, ScanOfNothingRecordsNothing) {
  engine::Scan scan(pipelines());
  engine::Scan::Scratch scratch(context(), 16);
  engine::Buffer buffer = engine::device_buffer<uint32_t>(context(), 16, "empty scan");
  engine::CommandBatch batch(context());
  scan.record(batch, buffer, buffer, 0, scratch);
  EXPECT_EQ(batch.dispatch_count(), 0u);
  batch.submit_and_wait();
}

TEST_F(GpuTest, ScanRefusesCountsBeyondScratch) {
  engine::Scan scan(pipelines());
  engine::Scan::Scratch scratch(context(), 100);
  engine::Buffer buffer = engine::device_buffer<uint32_t>(context(), 200, "scan too big");
  engine::CommandBatch batch(context());
  EXPECT_THROW(scan.record(batch, buffer, buffer, 200, scratch), engine::EngineError);
}

}  // namespace
}  // namespace e2egs::testing
