// CommandBatch's timed passes: one profiler entry per outermost pass, whatever the wrappers
// recorded inside it name (the benchmarks time a kernel wrapper that opens its own pass).

#include "engine/profiler.hpp"
#include "tests/gpu_test.hpp"

namespace e2egs::testing {
namespace {

class PassTimingTest : public GpuTest {
 protected:
  engine::Buffer buffer_ = engine::device_buffer<uint32_t>(context(), 1024, "pass timing test buffer");
  engine::BufferRange range() const { return engine::BufferRange(buffer_); }
};

std::vector<std::string> names_of(const engine::Profiler& profiler) {
  std::vector<std::string> names;
  for (const engine::Profiler::Pass& pass : profiler.passes()) names.push_back(pass.name);
  return names;
}

TEST_F(PassTimingTest, SequentialPassesAreTimedApart) {
  engine::Profiler profiler;
  engine::CommandBatch batch(context(), &profiler);
  {
    engine::PassScope pass(batch, "first");
    batch.fill(range(), 1);
  }
  batch.barrier();
  {
    engine::PassScope pass(batch, "second");
    batch.fill(range(), 2);
  }
  batch.submit_and_wait();
  EXPECT_EQ(names_of(profiler), (std::vector<std::string>{"first", "second"}));
  for (const engine::Profiler::Pass& pass : profiler.passes()) {
    EXPECT_EQ(pass.count, 1u) << pass.name;
    EXPECT_TRUE(std::isfinite(pass.total_ms) && pass.total_ms >= 0.0) << pass.name << ": " << pass.total_ms;
  }
  EXPECT_EQ(engine::download<uint32_t>(context(), buffer_, 1)[0], 2u);
}

TEST_F(PassTimingTest, APassInsideAnotherIsTimedAsPartOfIt) {
  engine::Profiler profiler;
  engine::CommandBatch batch(context(), &profiler);
  {
    engine::PassScope outer(batch, "outer");
    batch.fill(range(), 1);
    {
      engine::PassScope inner(batch, "inner");
      batch.barrier();
      batch.fill(range(), 3);
    }
    batch.barrier();
  }
  {
    engine::PassScope after(batch, "after");  // the outer pass has ended: this one is timed
    batch.fill(range(), 4);
  }
  batch.submit_and_wait();
  EXPECT_EQ(names_of(profiler), (std::vector<std::string>{"outer", "after"}));
  EXPECT_EQ(engine::download<uint32_t>(context(), buffer_, 1)[0], 4u);
}

TEST_F(PassTimingTest, APassOpenAtSubmitEndsThereAndTheNextBatchStartsClean) {
  engine::Profiler profiler;
  engine::CommandBatch batch(context(), &profiler);
  {
    engine::PassScope pass(batch, "open at submit");
    batch.fill(range(), 5);
    batch.submit_and_wait();
  }  // its end after the submit changes nothing
  {
    engine::PassScope pass(batch, "next");
    batch.fill(range(), 6);
  }
  batch.submit_and_wait();
  EXPECT_EQ(names_of(profiler), (std::vector<std::string>{"open at submit", "next"}));
  for (const engine::Profiler::Pass& pass : profiler.passes()) EXPECT_EQ(pass.count, 1u) << pass.name;
  EXPECT_EQ(engine::download<uint32_t>(context(), buffer_, 1)[0], 6u);
}

TEST_F(PassTimingTest, WithoutAProfilerPassesRecordNothing) {
  engine::CommandBatch batch(context());
  {
    engine::PassScope outer(batch, "outer");
    engine::PassScope inner(batch, "inner");
    batch.fill(range(), 7);
  }
  batch.submit_and_wait();
  EXPECT_EQ(engine::download<uint32_t>(context(), buffer_, 1)[0], 7u);
}

}  // namespace
}  // namespace e2egs::testing
