// The CPU double-precision oracle on the workload of `e2egs bench splat` (tools/bench_splat_scene.hpp),
// for the GPU/CPU ratio in the benchmark table: one forward render, and one training iteration (two
// renders, event synthesis and loss, two backward passes). Single-threaded and O(pixels x Gaussians)
// by design (it is the tests' oracle, not an optimised CPU renderer).
//
//   e2egs_reference_bench WIDTH HEIGHT GAUSSIANS

#include "tests/reference/loss_reference.hpp"
#include "tests/reference/splat_reference.hpp"
#include "tests/splat/gpu_scene.hpp"
#include "tools/bench_splat_scene.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace e2egs;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s WIDTH HEIGHT GAUSSIANS\n", argv[0]);
    return 2;
  }
  const uint32_t width = std::atoi(argv[1]), height = std::atoi(argv[2]), count = std::atoi(argv[3]);
  const tools::BenchCamera bc = tools::bench_camera(width, height);
  const reference::Camera camera{bc.fx, bc.fy, bc.cx, bc.cy, int(width), int(height)};
  std::vector<reference::Gaussian> scene;
  for (const auto& g : tools::bench_scene(count, bc, 1)) scene.push_back(testing::from_gpu(g));
  const reference::RenderOptions options{0.1, 1.0 / 255.0};
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };

  auto start = Clock::now();
  const auto r0 = reference::render(scene, camera, Eigen::Isometry3d::Identity(), options);
  const double forward = seconds(start);

  start = Clock::now();
  const auto a = reference::render(scene, camera, Eigen::Isometry3d::Identity(), options);
  const auto b = reference::render(scene, camera, tools::bench_pose_end(), options);
  const reference::Image e_hat = reference::synthesize_events(a.intensity, b.intensity, reference::LogMode::kLinLog);
  const reference::Image measured = reference::Image::Zero(height, width);
  const reference::Image edges = reference::Image::Constant(height, width, 0.5);
  const auto loss = reference::event_loss(e_hat, measured, edges, {}, 1.0, 0.2);
  const auto g = reference::synthesize_events_backward(a.intensity, b.intensity, reference::LogMode::kLinLog, loss.d_total);
  reference::render_backward(scene, camera, Eigen::Isometry3d::Identity(), options, a, {g.intensity0, {}, {}});
  reference::render_backward(scene, camera, tools::bench_pose_end(), options, b, {g.intensity1, {}, {}});
  const double iteration = seconds(start);
  std::printf("CPU reference, %ux%u, %u Gaussians: forward %.1f ms, training iteration %.1f ms (loss %.4g, %d px)\n",
              width, height, count, forward * 1e3, iteration * 1e3, loss.total, int(r0.intensity.size()));
  return 0;
}
