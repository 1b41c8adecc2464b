#include "host/pipeline/event_depth.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace e2egs::host::pipeline {

namespace {

// Events closer in time than this share one pose: the camera moves far less than a pixel in it.
constexpr double kPoseInterval = 2e-4;

// A vote spread over the four pixels around (u, v); integer coordinates are pixel centres.
void add_bilinear(float* slice, uint32_t width, uint32_t height, double u, double v) {
  const double fu = std::floor(u), fv = std::floor(v), a = u - fu, b = v - fv;
  const int u0 = int(fu), v0 = int(fv);
  const double weight[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
  for (int k = 0; k < 4; ++k) {
    const int x = u0 + (k & 1), y = v0 + (k >> 1);
    if (x >= 0 && y >= 0 && x < int(width) && y < int(height)) slice[size_t(y) * width + size_t(x)] += float(weight[k]);
  }
}

// Mean of `values` over the (2 r + 1)^2 box around each pixel (clipped at the border), from a
// summed-area table.
std::vector<double> box_mean(const std::vector<float>& values, uint32_t W, uint32_t H, uint32_t r) {
  std::vector<double> sat(size_t(W + 1) * (H + 1), 0.0);
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x)
      sat[size_t(y + 1) * (W + 1) + x + 1] = values[size_t(y) * W + x] + sat[size_t(y) * (W + 1) + x + 1] +
                                             sat[size_t(y + 1) * (W + 1) + x] - sat[size_t(y) * (W + 1) + x];
  std::vector<double> mean(values.size());
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const uint32_t x0 = x >= r ? x - r : 0, y0 = y >= r ? y - r : 0;
      const uint32_t x1 = std::min(W, x + r + 1), y1 = std::min(H, y + r + 1);
      const double sum = sat[size_t(y1) * (W + 1) + x1] - sat[size_t(y0) * (W + 1) + x1] -
                         sat[size_t(y1) * (W + 1) + x0] + sat[size_t(y0) * (W + 1) + x0];
      mean[size_t(y) * W + x] = sum / double((x1 - x0) * (y1 - y0));
    }
  return mean;
}

}  // namespace

EventDepthResult event_depth(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                             const std::function<Eigen::Isometry3d(double)>& pose_at,
                             const Eigen::Isometry3d& T_cw_reference, const EventDepthSettings& s) {
  if (camera.width == 0 || camera.height == 0) throw std::invalid_argument("event_depth: empty camera");
  if (s.planes < 2) throw std::invalid_argument(fmt::format("event_depth: {} planes (at least 2)", s.planes));
  if (!(s.depth_min > 0 && s.depth_max > s.depth_min && std::isfinite(s.depth_max)))
    throw std::invalid_argument(fmt::format("event_depth: depth range [{}, {}]", s.depth_min, s.depth_max));
  const uint32_t W = camera.width, H = camera.height;
  const size_t pixels = size_t{W} * H;
  last = std::min(last, events.size());

  // Plane i at inverse depth 1/depth_max + i step: equal steps of disparity for any baseline.
  const double w_far = 1.0 / s.depth_max, step = (1.0 / s.depth_min - w_far) / (s.planes - 1);
  std::vector<double> plane_depth(s.planes);
  for (uint32_t i = 0; i < s.planes; ++i) plane_depth[i] = 1.0 / (w_far + i * step);

  EventDepthResult result;
  // Each event's viewing ray in the reference frame, c + lambda d, met at each plane z = Z: the
  // rays of a block of events first (pose_at is called here only, in event order), then the planes
  // shared out among threads. Every plane's votes still arrive in event order, so the sums are the
  // same whatever the thread count.
  struct Ray {
    Eigen::Vector3d c, d;
  };
  constexpr size_t kBlock = size_t{1} << 16;  // rays held at once (3 MiB)
  const size_t stride = std::max<uint32_t>(1, s.event_stride);
  const size_t sampled = first < last ? (last - first + stride - 1) / stride : 0;
  const uint32_t wanted = s.threads > 0 ? s.threads
                                        : std::min<size_t>(std::thread::hardware_concurrency(), sampled / 4096 + 1);
  const uint32_t threads = std::clamp<uint32_t>(wanted, 1u, std::min(8u, s.planes));
  std::vector<float> dsi(pixels * s.planes, 0.0f);
  std::vector<Ray> rays;
  rays.reserve(std::min(sampled, kBlock));
  std::vector<std::vector<uint8_t>> voted(threads);
  auto vote = [&](uint32_t part) {
    voted[part].assign(rays.size(), 0);
    for (size_t r = 0; r < rays.size(); ++r) {
      const Eigen::Vector3d& c = rays[r].c;
      const Eigen::Vector3d& d = rays[r].d;
      for (uint32_t i = part; i < s.planes; i += threads) {
        const double Z = plane_depth[i], lambda = (Z - c.z()) / d.z();
        if (!(lambda > 0)) continue;
        const double u = camera.fx * (c.x() + lambda * d.x()) / Z + camera.cx;
        const double v = camera.fy * (c.y() + lambda * d.y()) / Z + camera.cy;
        if (!(u > -1 && v > -1 && u < W && v < H)) continue;
        add_bilinear(dsi.data() + size_t(i) * pixels, W, H, u, v);
        voted[part][r] = 1;
      }
    }
  };
  Eigen::Isometry3d T_ref_event = Eigen::Isometry3d::Identity();
  double pose_time = -INFINITY;
  for (size_t e = first; e < last;) {
    rays.clear();
    for (; e < last && rays.size() < kBlock; e += stride) {
      if (std::abs(events.t[e] - pose_time) > kPoseInterval) {
        pose_time = events.t[e];
        T_ref_event = T_cw_reference * pose_at(pose_time).inverse(Eigen::Isometry);
      }
      const Eigen::Vector3d d = T_ref_event.linear() * Eigen::Vector3d((events.x[e] - camera.cx) / camera.fx,
                                                                       (events.y[e] - camera.cy) / camera.fy, 1.0);
      if (std::abs(d.z()) > 1e-12) rays.push_back({T_ref_event.translation(), d});
    }
    {
      std::vector<std::jthread> workers;
      for (uint32_t part = 1; part < threads; ++part) workers.emplace_back(vote, part);
      vote(0);
    }
    for (size_t r = 0; r < rays.size(); ++r) {
      bool any = false;
      for (uint32_t part = 0; part < threads; ++part) any = any || voted[part][r];
      result.events_used += any;
    }
  }

  // Per pixel: the plane of most votes, refined by a parabola through its neighbours in inverse
  // depth; the confidence is that plane's count.
  std::vector<double> inverse_depth(pixels, 0.0);
  std::vector<uint8_t> distinct(pixels, 0);
  result.votes.assign(pixels, 0.0f);
  for (size_t p = 0; p < pixels; ++p) {
    uint32_t best = 0;
    double sum = dsi[p];
    for (uint32_t i = 1; i < s.planes; ++i) {
      sum += dsi[i * pixels + p];
      if (dsi[i * pixels + p] > dsi[best * pixels + p]) best = i;
    }
    distinct[p] = dsi[best * pixels + p] > 0 && dsi[best * pixels + p] >= s.min_peak_ratio * sum / s.planes;
    double offset = 0.0;
    if (best > 0 && best + 1 < s.planes) {
      const double a = dsi[(best - 1) * pixels + p], b = dsi[best * pixels + p], c = dsi[(best + 1) * pixels + p];
      const double curvature = a - 2 * b + c;
      if (curvature < 0) offset = std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5);
    }
    result.votes[p] = dsi[best * pixels + p];
    inverse_depth[p] = w_far + (best + offset) * step;
  }

  double sum = 0.0, sum_squares = 0.0;
  for (float v : result.votes) sum += v, sum_squares += double(v) * v;
  result.focus = sum > 0 ? sum_squares / sum : 0.0;
  if (!s.depth_map) return result;

  // Keep the ridges: strong enough against the whole image and against the neighbourhood.
  const float peak = *std::max_element(result.votes.begin(), result.votes.end());
  const std::vector<double> local = box_mean(result.votes, W, H, s.local_radius);
  std::vector<uint8_t> kept(pixels, 0);
  for (size_t p = 0; p < pixels; ++p)
    kept[p] = distinct[p] && result.votes[p] >= s.min_confidence * peak && result.votes[p] > s.local_margin * local[p];

  result.depth = DepthImage{W, H, std::vector<float>(pixels, 0.0f)};
  const int r = int(s.median_radius);
  std::vector<double> window;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      if (!kept[p]) continue;
      window.clear();
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = int(x) + dx, yy = int(y) + dy;
          if (xx >= 0 && yy >= 0 && xx < int(W) && yy < int(H) && kept[size_t(yy) * W + xx])
            window.push_back(inverse_depth[size_t(yy) * W + xx]);
        }
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      result.depth.depth[p] = float(1.0 / window[window.size() / 2]);
      ++result.pixels_kept;
    }
  // Gaussians sit near edges, rarely on the one pixel the ridge test keeps: lend them its depth
  // (the median of the kept, filtered depths in the box).
  const int f = int(s.fill_radius);
  if (f == 0) return result;
  std::vector<float> near;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      if (kept[p]) continue;
      near.clear();
      for (int dy = -f; dy <= f; ++dy)
        for (int dx = -f; dx <= f; ++dx) {
          const int xx = int(x) + dx, yy = int(y) + dy;
          if (xx >= 0 && yy >= 0 && xx < int(W) && yy < int(H) && kept[size_t(yy) * W + xx])
            near.push_back(result.depth.depth[size_t(yy) * W + xx]);
        }
      if (near.empty()) continue;
      std::nth_element(near.begin(), near.begin() + near.size() / 2, near.end());
      result.depth.depth[p] = near[near.size() / 2];
      ++result.pixels_filled;
    }
  return result;
}

}  // namespace e2egs::host::pipeline
