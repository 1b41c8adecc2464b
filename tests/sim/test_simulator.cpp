#include "host/sim/sim_output.hpp"
#include "host/sim/simulator.hpp"
#include "tests/gpu_test.hpp"
#include "tests/temp_dir.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace e2egs::testing {
namespace {

// A camera sliding along world x in front of a wall whose left half is dark and right half
// bright: every pixel the edge sweeps over sees one step of log intensity.
const char* kStepEdge = R"(
name = "step_edge"
duration = 0.4
seed = 7
keyframes = [
  { t = 0.0, position = [-0.3, 0, 0], look_at = [-0.3, 0, 1] },
  { t = 0.4, position = [0.3, 0, 0], look_at = [0.3, 0, 1] },
]
[camera]
width = 48
height = 32
fx = 40.0
fy = 40.0
[sensor]
contrast_threshold = 0.25
threshold_sigma = 0.0
[render]
supersample = 3
ambient = 1.0
[[objects]]
kind = "room"
size = [20, 20, 4]
texture = "step"
texture_scale = 100.0
albedo = 0.5
contrast = 0.6
)";

double log_intensity(double intensity, double eps) { return std::log(eps + intensity); }

class SimulatorTest : public GpuTest {
 protected:
  host::sim::Scene scene(const char* text, std::vector<std::pair<std::string, std::string>> overrides = {}) {
    return host::sim::parse_scene(text, "test.toml", overrides);
  }
};

// Progress after every step: the count of events so far never goes back and ends at the
// stream's size (a block just moved into the stream was counted twice); a run stopped early is
// the full run's stream up to that step, each event once.
TEST_F(SimulatorTest, ProgressCountsEachEventOnceAndAStopKeepsAPrefix) {
  const host::sim::Scene s = scene(kStepEdge);
  host::sim::Simulator sim(context(), pipelines(), s);
  std::vector<std::pair<double, uint64_t>> reports;
  const host::EventStream full = sim.run(
      nullptr, [&](double t, uint64_t n) { return reports.emplace_back(t, n), true; }, std::chrono::milliseconds(0));
  ASSERT_GT(reports.size(), 10u);
  for (size_t i = 1; i < reports.size(); ++i)
    EXPECT_GE(reports[i].second, reports[i - 1].second) << "report " << i << " at t = " << reports[i].first;
  EXPECT_EQ(reports.back().second, full.size());
  EXPECT_EQ(reports.back().first, s.duration);

  const size_t stop = reports.size() / 2;
  size_t calls = 0;
  double stopped_at = 0;
  const host::EventStream part = sim.run(
      nullptr, [&](double t, uint64_t) { return stopped_at = t, ++calls < stop; }, std::chrono::milliseconds(0));
  EXPECT_EQ(calls, stop);
  ASSERT_GT(part.size(), 0u);
  ASSERT_LT(part.size(), full.size());
  EXPECT_EQ(part.size(), reports[stop - 1].second);
  for (size_t i = 0; i < part.size(); ++i) {
    ASSERT_EQ(part.t[i], full.t[i]) << i;
    ASSERT_EQ(part.x[i], full.x[i]) << i;
    ASSERT_EQ(part.y[i], full.y[i]) << i;
    ASSERT_EQ(part.p[i], full.p[i]) << i;
  }
  EXPECT_LE(part.t.back(), stopped_at);
}

TEST_F(SimulatorTest, TranslatingStepEdgeGivesTheAnalyticEventCountPerPixel) {
  const host::sim::Scene s = scene(kStepEdge);
  host::sim::Simulator sim(context(), pipelines(), s);
  const host::sim::Frame start = sim.render(0.0), end = sim.render(s.duration);
  const host::EventStream events = sim.run();
  ASSERT_GT(events.size(), 0u);

  std::vector<int> positive(s.width * s.height, 0), negative(s.width * s.height, 0);
  for (size_t i = 0; i < events.size(); ++i) (events.p[i] > 0 ? positive : negative)[events.y[i] * s.width + events.x[i]]++;
  const double c = s.sensor.contrast_positive;
  size_t crossed = 0;
  for (size_t p = 0; p < positive.size(); ++p) {
    const double change = log_intensity(end.intensity[p], s.sensor.log_eps) - log_intensity(start.intensity[p], s.sensor.log_eps);
    const double expected = std::fabs(change) / c;
    const int n = positive[p] + negative[p];
    EXPECT_LE(std::fabs(n - expected), 1.0) << "pixel " << p << ": " << n << " events, |dL|/C = " << expected;
    if (expected > 2) {
      ++crossed;
      // The edge moves one way: all events of a pixel share the sign of its change.
      EXPECT_EQ(change > 0 ? negative[p] : positive[p], 0) << "pixel " << p;
    }
  }
  // The wall is 2 m away and the camera moves 0.6 m: the edge sweeps 12 of 48 columns.
  EXPECT_GT(crossed, s.width * s.height / 6) << "the edge should sweep a good part of the image";
}

TEST_F(SimulatorTest, TimestampsAreMonotonicAndInsideTheRun) {
  const host::sim::Scene s = scene(kStepEdge);
  host::sim::Simulator sim(context(), pipelines(), s);
  const host::EventStream events = sim.run();
  ASSERT_GT(events.size(), 0u);
  EXPECT_GE(events.t.front(), 0.0);
  EXPECT_LE(events.t.back(), s.duration);
  for (size_t i = 1; i < events.size(); ++i) ASSERT_LE(events.t[i - 1], events.t[i]) << "event " << i;
}

TEST_F(SimulatorTest, IntegratedEventsReproduceTheLogChangeWithinOneThreshold) {
  // A textured room with per-pixel threshold spread, no noise, no refractory period.
  const host::sim::Scene s = scene(kStepEdge, {{"sensor.threshold_sigma", "0.03"},
                                               {"objects[0].texture", "\"noise\""}});
  host::sim::Simulator sim(context(), pipelines(), s);
  const host::sim::Frame start = sim.render(0.0), end = sim.render(s.duration);
  const host::EventStream events = sim.run();
  std::vector<double> integral(s.width * s.height, 0.0);
  for (size_t i = 0; i < events.size(); ++i) {
    const size_t p = events.y[i] * s.width + events.x[i];
    integral[p] += events.p[i] > 0 ? sim.contrast_positive()[p] : -double(sim.contrast_negative()[p]);
  }
  for (size_t p = 0; p < integral.size(); ++p) {
    const double change = log_intensity(end.intensity[p], s.sensor.log_eps) - log_intensity(start.intensity[p], s.sensor.log_eps);
    const double c = std::max(sim.contrast_positive()[p], sim.contrast_negative()[p]);
    EXPECT_LE(std::fabs(integral[p] - change), c + 1e-4) << "pixel " << p;
  }
}

TEST_F(SimulatorTest, SameSeedGivesByteIdenticalOutput) {
  const host::sim::Scene s = scene(kStepEdge, {{"sensor.shot_noise_rate", "20"}, {"sensor.threshold_sigma", "0.03"}});
  TempDir dir;
  for (const char* name : {"a.txt", "b.txt"}) {
    host::sim::Simulator sim(context(), pipelines(), s);
    host::sim::write_ecd_events(dir / name, sim.run());
  }
  std::ifstream a(dir / "a.txt", std::ios::binary), b(dir / "b.txt", std::ios::binary);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_GT(sa.str().size(), 1000u);
  EXPECT_TRUE(sa.str() == sb.str());
}

TEST_F(SimulatorTest, ShotNoiseAddsEventsAtTheConfiguredRate) {
  // A static camera in a flat room: only noise fires.
  const host::sim::Scene s = scene(kStepEdge, {{"sensor.shot_noise_rate", "50"},
                                               {"objects[0].texture", "\"constant\""}});
  host::sim::Simulator sim(context(), pipelines(), s);
  const host::EventStream events = sim.run();
  const double expected = 50.0 * s.duration * s.width * s.height;
  EXPECT_NEAR(static_cast<double>(events.size()), expected, 5 * std::sqrt(expected) + 0.02 * expected);
}

TEST_F(SimulatorTest, DepthIsTheDistanceAlongTheOpticalAxis) {
  const host::sim::Scene s = scene(kStepEdge);
  host::sim::Simulator sim(context(), pipelines(), s);
  const host::sim::Frame f = sim.render(0.0);
  // The far wall, 2 m ahead and facing the camera: z = 2 m at every pixel.
  for (float d : f.depth) EXPECT_NEAR(d, 2.0, 1e-4);
}

}  // namespace
}  // namespace e2egs::testing
