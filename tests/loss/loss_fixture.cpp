#include "tests/loss/loss_fixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace e2egs::testing {

using reference::Image;

float linlog_knee_float() {
  float k = static_cast<float>(reference::kLinLogKnee / 255.0);
  while (255.0 * double(k) < reference::kLinLogKnee) k = std::nextafter(k, 2.0f);
  while (255.0 * double(std::nextafter(k, 0.0f)) >= reference::kLinLogKnee) k = std::nextafter(k, 0.0f);
  return k;
}

reference::LogMode to_reference(host::IntensityTransform t) {
  return t == host::IntensityTransform::Log ? reference::LogMode::kLog : reference::LogMode::kLinLog;
}

LossPlanes random_loss_planes(uint32_t width, uint32_t height, uint32_t seed, host::IntensityTransform transform) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  LossPlanes p;
  p.width = width;
  p.height = height;
  const size_t count = p.pixels();
  const double fx = 0.15 + 0.3 * u(rng), fy = 0.1 + 0.3 * u(rng), phase = 6.3 * u(rng);
  const double sx = 0.3 + 0.7 * u(rng), sy = 0.6 * u(rng);
  auto pattern = [&](double x, double y) {
    // Values from ~0.004 (255 I ~ 1, lin-log's linear branch) to ~1.
    const double v = 0.45 + 0.5 * std::sin(fx * x + phase) * std::cos(fy * y - 0.5 * phase);
    return std::clamp(v, 0.004, 1.0);
  };
  const float knee = linlog_knee_float();
  for (auto* v : {&p.intensity0, &p.intensity1, &p.alpha0, &p.alpha1, &p.events, &p.edges}) v->resize(count);
  for (size_t i = 0; i < count; ++i) {
    const double x = double(i % width), y = double(i / width);
    p.intensity0[i] = float(pattern(x, y) * (1.0 + 0.02 * n(rng)));
    p.intensity1[i] = float(pattern(x + sx, y + sy) * (1.0 + 0.02 * n(rng)));
    for (float* v : {&p.intensity0[i], &p.intensity1[i]}) {
      const double r = u(rng);
      if (r < 0.03) *v = knee;
      else if (r < 0.06) *v = std::nextafter(knee, 0.0f);
      else if (r < 0.1) *v = float(knee * (1.0 + 0.01 * n(rng)));
    }
    p.alpha0[i] = float(u(rng));
    p.alpha1[i] = float(u(rng));
    p.edges[i] = u(rng) < 0.6 ? 0.0f : float(u(rng));
  }
  const Image e_hat = reference::synthesize_events(to_image(p.intensity0, width, height),
                                                   to_image(p.intensity1, width, height), to_reference(transform));
  for (size_t i = 0; i < count; ++i) p.events[i] = float(0.8 * e_hat(i / width, i % width) + 0.05 * n(rng));
  return p;
}

Image to_image(const std::vector<float>& values, uint32_t width, uint32_t height) {
  Image img(height, width);
  for (size_t i = 0; i < values.size(); ++i) img(i / width, i % width) = values[i];
  return img;
}

namespace {

std::vector<float> slice(const std::vector<float>& v, size_t begin, size_t count) {
  return {v.begin() + static_cast<std::ptrdiff_t>(begin), v.begin() + static_cast<std::ptrdiff_t>(begin + count)};
}

}  // namespace

LossRun run_event_loss(const engine::Context& context, engine::PipelineCache& cache, const LossPlanes& p,
                       const host::EventLossSettings& settings, float gradient_weight, const LossRunOptions& options) {
  const size_t n = p.pixels();
  const VkDeviceSize plane = n * sizeof(float);
  // Renders: intensity then alpha, then a plane of garbage the kernels must not touch.
  auto render = [&](const std::vector<float>& intensity, const std::vector<float>& alpha) {
    engine::Buffer b = engine::device_buffer<float>(context, 3 * n, "test render");
    fill_garbage(context, b);
    engine::upload(context, b, intensity);
    engine::upload(context, b, alpha, plane);
    return b;
  };
  engine::Buffer render0 = render(p.intensity0, p.alpha0), render1 = render(p.intensity1, p.alpha1);
  constexpr size_t kEventsAt = 37, kEdgesGap = 11;
  const size_t edges_at = kEventsAt + n + kEdgesGap;
  engine::Buffer maps = engine::device_buffer<float>(context, edges_at + n + 1, "test E and M");
  fill_garbage(context, maps);
  engine::upload(context, maps, p.events, kEventsAt * 4);
  engine::upload(context, maps, p.edges, edges_at * 4);
  constexpr VkDeviceSize kResult = sizeof(shared::LossResult);
  engine::Buffer results = engine::device_buffer<shared::LossResult>(context, LossRun::kSlots + 1, "test loss results");
  const size_t grad1_at = LossRun::kHead + n + LossRun::kGap;
  const size_t grad_floats = grad1_at + n + LossRun::kTail;
  engine::Buffer grads = engine::device_buffer<float>(context, grad_floats, "test loss gradients");
  fill_garbage(context, results);
  fill_garbage(context, grads);

  host::EventLoss loss(context, cache, p.width, p.height);
  fill_garbage(context, loss.events_hat_and_mask());
  host::EventLossInputs in;
  in.intensity0 = engine::BufferRange(render0, 0, plane);
  in.intensity1 = engine::BufferRange(render1, 0, plane);
  if (options.bind_alpha) {
    in.alpha0 = engine::BufferRange(render0, plane, plane);
    in.alpha1 = engine::BufferRange(render1, plane, plane);
  }
  in.events = engine::BufferRange(maps, kEventsAt * 4, plane);
  if (options.bind_edges) in.edges = engine::BufferRange(maps, edges_at * 4, plane);
  host::EventLossOutputs out;
  out.results = engine::BufferRange(results, kResult, LossRun::kSlots * kResult);
  if (options.gradients) {
    out.grad_intensity0 = engine::BufferRange(grads, LossRun::kHead * 4, plane);
    out.grad_intensity1 = engine::BufferRange(grads, grad1_at * 4, plane);
  }
  engine::CommandBatch batch(context);
  loss.record(batch, in, out, settings, LossRun::kSlot, gradient_weight);
  batch.submit_and_wait();

  LossRun r;
  r.before_results = host::download_loss_results(context, results, 1)[0];
  r.results = host::download_loss_results(context, results, LossRun::kSlots, kResult);
  r.gradients = engine::download<float>(context, grads, grad_floats);
  r.grad0 = slice(r.gradients, LossRun::kHead, n);
  r.grad1 = slice(r.gradients, grad1_at, n);
  r.events_hat = loss.download_events_hat();
  r.mask = loss.download_mask();
  return r;
}

LossExpected expected_event_loss(const LossPlanes& p, const host::EventLossSettings& s, float gradient_weight) {
  const uint32_t w = p.width, h = p.height;
  const reference::LogMode mode = to_reference(s.transform);
  const Image i0 = to_image(p.intensity0, w, h), i1 = to_image(p.intensity1, w, h);
  LossExpected e;
  e.events_hat = reference::synthesize_events(i0, i1, mode);
  e.mask = Image::Zero(h, w);
  const int64_t b = s.border;
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const size_t i = size_t{y} * w + x;
      const bool inside = x >= b && y >= b && x < int64_t{w} - b && y < int64_t{h} - b;
      const bool opaque =
          !(s.alpha_threshold > 0.0f) || (p.alpha0[i] > s.alpha_threshold && p.alpha1[i] > s.alpha_threshold);
      e.mask(y, x) = inside && opaque ? 1.0 : 0.0;
    }
  const Image edges = s.beta == 0.0f ? Image::Zero(h, w) : to_image(p.edges, w, h);
  e.loss = reference::event_loss(e.events_hat, to_image(p.events, w, h), edges, e.mask, s.beta, s.lambda, s.blur_share);
  const reference::EventGradients g = reference::synthesize_events_backward(i0, i1, mode, e.loss.d_total);
  e.grad0 = gradient_weight * g.intensity0;
  e.grad1 = gradient_weight * g.intensity1;
  return e;
}

PlaneError plane_error(const std::vector<float>& gpu, const Image& ref) {
  PlaneError e;
  for (size_t i = 0; i < gpu.size(); ++i) {
    const double g = gpu[i], r = ref(Eigen::Index(i / ref.cols()), Eigen::Index(i % ref.cols()));
    if (std::isnan(g) != std::isnan(r) || std::isinf(g) != std::isinf(r)) {
      ++e.mismatches;
      continue;
    }
    if (!std::isfinite(g)) continue;
    if (std::fabs(g - r) > e.max_abs) {
      e.max_abs = std::fabs(g - r);
      e.worst = i;
    }
  }
  return e;
}

}  // namespace e2egs::testing
