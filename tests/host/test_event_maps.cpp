#include "host/gpu/event_maps.hpp"
#include "tests/gpu_test.hpp"

#include <cmath>

namespace e2egs::testing {
namespace {

host::EventStream random_stream(host::SensorSize sensor, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  // Clustered coordinates so that many events share pixels (atomic contention, large counts).
  std::uniform_int_distribution<uint32_t> col(0, sensor.width - 1), row(0, sensor.height - 1), coin(0, 3);
  host::EventStream s;
  s.sensor = sensor;
  double t = 0;
  for (size_t i = 0; i < n; ++i) {
    t += 1e-6 * (coin(rng) + 1);
    const bool hot = coin(rng) == 0;
    s.push_back(t, static_cast<uint16_t>(hot ? col(rng) % 8 : col(rng)), static_cast<uint16_t>(hot ? 3 : row(rng)),
                coin(rng) < 2 ? int8_t{1} : int8_t{-1});
  }
  return s;
}

// The CPU oracle: per-window counts and C+ n+ - C- n- in double.
struct Reference {
  std::vector<uint32_t> counts;
  std::vector<double> maps;
};
Reference reference(const host::EventStream& s, const std::vector<host::IndexWindow>& windows, host::Contrast c) {
  const size_t pixels = size_t{s.sensor.width} * s.sensor.height;
  Reference r{std::vector<uint32_t>(2 * windows.size() * pixels, 0), std::vector<double>(windows.size() * pixels, 0)};
  for (size_t w = 0; w < windows.size(); ++w)
    for (uint32_t i = windows[w].begin; i < windows[w].end; ++i) {
      const size_t pixel = size_t{s.y[i]} * s.sensor.width + s.x[i];
      r.counts[(2 * w + (s.p[i] > 0 ? 0 : 1)) * pixels + pixel] += 1;
      r.maps[w * pixels + pixel] += s.p[i] > 0 ? c.positive : -double(c.negative);
    }
  return r;
}

class AccumulationTest : public GpuTest, public ::testing::WithParamInterface<uint32_t> {};

// Parameter: count-plane replicas (1 = the GPU layout; more = the CPU-device layout).
TEST_P(AccumulationTest, MatchesCpuReferenceOverBatchedWindows) {
  const host::SensorSize sensor{173, 61};  // odd sizes: no accidental alignment
  const host::EventStream events = random_stream(sensor, 300000, 3);
  const std::vector<host::IndexWindow> windows = {
      {0, 300000}, {0, 1}, {1000, 1000} /* empty */, {12345, 98765}, {299999, 300000}, {5000, 250000}, {7, 8}};
  const host::Contrast contrast{0.2f, 0.15f};

  host::DeviceEvents device_events(context(), events);
  host::EventMapBuffers buffers(context(), sensor, static_cast<uint32_t>(windows.size()), GetParam());
  ASSERT_EQ(buffers.replicas, GetParam());
  fill_garbage(context(), buffers.counts);
  fill_garbage(context(), buffers.maps);
  host::EventMapAccumulator accumulator(pipelines());
  engine::CommandBatch batch(context());
  accumulator.record(batch, device_events, windows, contrast, buffers);
  batch.submit_and_wait();

  const size_t pixels = buffers.pixels();
  const auto counts = engine::download<uint32_t>(context(), buffers.counts, 2 * windows.size() * pixels);
  const auto maps = engine::download<float>(context(), buffers.maps, windows.size() * pixels);
  const Reference expected = reference(events, windows, contrast);
  EXPECT_EQ(counts, expected.counts);
  size_t bad = 0;
  for (size_t i = 0; i < maps.size(); ++i) {
    // Counts are exact; the only error is float rounding of C * n (relative 2^-23 per product).
    const double tolerance = 1e-6 * (std::fabs(expected.maps[i]) + 1.0);
    if (!(std::fabs(maps[i] - expected.maps[i]) <= tolerance) && bad++ < 5)
      ADD_FAILURE() << "pixel " << i << ": GPU " << maps[i] << " vs CPU " << expected.maps[i];
  }
  EXPECT_EQ(bad, 0u);
}

INSTANTIATE_TEST_SUITE_P(Replicas, AccumulationTest, ::testing::Values(1u, 2u, 3u, 8u));

TEST(CountReplicas, OnePerCpuThreadOnCpusOneOnGpus) {
  engine::DeviceInfo gpu;
  gpu.type = VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU;
  gpu.max_storage_buffer_range = 1u << 30;
  EXPECT_EQ(host::default_count_replicas(gpu, {640, 480}, 4), 1u);
  engine::DeviceInfo cpu = gpu;
  cpu.type = VK_PHYSICAL_DEVICE_TYPE_CPU;
  EXPECT_GE(host::default_count_replicas(cpu, {640, 480}, 4), 1u);
  EXPECT_LE(host::default_count_replicas(cpu, {640, 480}, 4), 8u);
  cpu.max_storage_buffer_range = 2 * 640 * 480 * 4 * 4;  // room for exactly one replica of 4 windows
  EXPECT_EQ(host::default_count_replicas(cpu, {640, 480}, 4), 1u);
}

TEST_F(GpuTest, AccumulationIgnoresEventsOutsideTheSensor) {
  host::EventStream events;
  events.sensor = {16, 8};
  events.push_back(0.0, 3, 2, 1);
  events.push_back(0.1, 16, 2, 1);   // x == width
  events.push_back(0.2, 3, 8, -1);   // y == height
  events.push_back(0.3, 3, 2, -1);
  events.push_back(0.4, 3, 2, 1);
  host::DeviceEvents device_events(context(), events);
  const host::IndexWindow all{0, 5};
  const host::EventMaps maps = host::accumulate_event_maps(context(), pipelines(), device_events, {&all, 1}, {0.5f, 0.5f});
  for (size_t p = 0; p < 16 * 8; ++p) EXPECT_FLOAT_EQ(maps.maps[p], p == 2 * 16 + 3 ? 0.5f : 0.0f) << p;
  EXPECT_EQ(maps.counts[2 * 16 + 3], 2u);
  EXPECT_EQ(maps.counts[16 * 8 + 2 * 16 + 3], 1u);
}

TEST_F(GpuTest, AccumulationRejectsWindowsOutsideTheStream) {
  host::EventStream events = random_stream({8, 8}, 10, 1);
  host::DeviceEvents device_events(context(), events);
  const host::IndexWindow bad{5, 11};
  EXPECT_THROW(host::accumulate_event_maps(context(), pipelines(), device_events, {&bad, 1}, {}), std::invalid_argument);
}

TEST(EventStream, IndexRangeIsHalfOpenInTime) {
  host::EventStream s;
  s.sensor = {4, 4};
  for (double t : {0.0, 0.1, 0.1, 0.2, 0.3}) s.push_back(t, 0, 0, 1);
  EXPECT_EQ(s.index_range(0.1, 0.3), (std::pair<size_t, size_t>{1, 4}));
  EXPECT_EQ(s.index_range(-1, 10), (std::pair<size_t, size_t>{0, 5}));
  EXPECT_EQ(s.index_range(0.25, 0.25), (std::pair<size_t, size_t>{4, 4}));
  EXPECT_EQ(s.index_range(0.5, 0.4), (std::pair<size_t, size_t>{5, 5}));
}

TEST(PackEvents, LayoutMatchesTheSharedHeader) {
  host::EventStream s;
  s.sensor = {65535, 32767};
  s.push_back(0, 65534, 32766, 1);
  s.push_back(0, 1, 2, -1);
  const auto packed = host::pack_events(s);
  EXPECT_EQ(packed[0], 65534u | (32766u << 16) | 0x80000000u);
  EXPECT_EQ(packed[1], 1u | (2u << 16));
}

}  // namespace
}  // namespace e2egs::testing
