#include "host/edges/edge_drawing.hpp"

#include "host/io/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace e2egs::host {

Canvas::Canvas(SensorSize sensor, uint32_t s, Rgb fill) : width(sensor.width * s), height(sensor.height * s), scale(s) {
  if (s == 0) throw std::invalid_argument("canvas: scale is 0");
  rgb.resize(size_t{width} * height * 3);
  for (size_t i = 0; i < rgb.size(); i += 3) std::copy(fill.begin(), fill.end(), rgb.begin() + i);
}

Eigen::Vector2d Canvas::to_canvas(const Eigen::Vector2d& sensor) const {
  return (sensor.array() + 0.5) * double(scale) - 0.5;
}

Eigen::Vector2d Canvas::to_sensor(uint32_t i, uint32_t j) const {
  return {(i + 0.5) / scale - 0.5, (j + 0.5) / scale - 0.5};
}

void Canvas::blend(int64_t i, int64_t j, const Rgb& colour, float alpha) {
  if (i < 0 || j < 0 || i >= int64_t{width} || j >= int64_t{height}) return;
  float* p = &rgb[(size_t(j) * width + size_t(i)) * 3];
  for (int c = 0; c < 3; ++c) p[c] = (1.0f - alpha) * p[c] + alpha * colour[c];
}

Rgb Canvas::at(uint32_t i, uint32_t j) const {
  const float* p = &rgb[(size_t{j} * width + i) * 3];
  return {p[0], p[1], p[2]};
}

void Canvas::line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Rgb& colour, float alpha) {
  const Eigen::Vector2d ca = to_canvas(a), cb = to_canvas(b);
  // One sample per canvas pixel along the longer axis (a DDA), so no pixel is blended twice.
  const double steps = std::ceil(std::max(std::abs(cb.x() - ca.x()), std::abs(cb.y() - ca.y())));
  for (double s = 0; s <= steps; ++s) {
    const Eigen::Vector2d p = steps > 0 ? Eigen::Vector2d(ca + (cb - ca) * (s / steps)) : ca;
    blend(std::llround(p.x()), std::llround(p.y()), colour, alpha);
  }
}

void Canvas::dot(const Eigen::Vector2d& p, uint32_t radius, const Rgb& colour) {
  const Eigen::Vector2d c = to_canvas(p);
  const int64_t ci = std::llround(c.x()), cj = std::llround(c.y()), r = radius;
  for (int64_t j = cj - r; j <= cj + r; ++j)
    for (int64_t i = ci - r; i <= ci + r; ++i) blend(i, j, colour);
}

void Canvas::rectangle(uint32_t x0, uint32_t y0, uint32_t w, uint32_t h, const Rgb& colour, float alpha) {
  if (w == 0 || h == 0) return;
  const int64_t i0 = int64_t{x0} * scale, j0 = int64_t{y0} * scale;
  const int64_t i1 = int64_t{x0 + w} * scale - 1, j1 = int64_t{y0 + h} * scale - 1;
  for (int64_t i = i0; i <= i1; ++i) {
    blend(i, j0, colour, alpha);
    if (j1 != j0) blend(i, j1, colour, alpha);
  }
  for (int64_t j = j0 + 1; j < j1; ++j) {
    blend(i0, j, colour, alpha);
    if (i1 != i0) blend(i1, j, colour, alpha);
  }
}

void Canvas::ellipse(const Eigen::Vector2d& mean, const Eigen::Vector2d& u, double sigma_u, double sigma_v, double k,
                     const Rgb& colour) {
  const Eigen::Vector2d v(-u.y(), u.x());
  // The contour is at most 2 pi k max(sigma) sensor pixels long: two samples per canvas pixel.
  const double perimeter = 2.0 * std::numbers::pi * k * std::max(sigma_u, sigma_v) * scale;
  const int samples = std::max(16, int(std::ceil(2.0 * perimeter)));
  std::vector<uint8_t> drawn(size_t{width} * height, 0);  // fill each pixel once
  for (int s = 0; s < samples; ++s) {
    const double a = 2.0 * std::numbers::pi * s / samples;
    const Eigen::Vector2d c = to_canvas(mean + k * (sigma_u * std::cos(a) * u + sigma_v * std::sin(a) * v));
    const int64_t i = std::llround(c.x()), j = std::llround(c.y());
    if (i < 0 || j < 0 || i >= int64_t{width} || j >= int64_t{height}) continue;
    uint8_t& done = drawn[size_t(j) * width + size_t(i)];
    if (!done) blend(i, j, colour);
    done = 1;
  }
}

uint32_t inspection_scale(SensorSize sensor) {
  const uint32_t longer = std::max(sensor.width, sensor.height);
  if (longer == 0) return 1;
  return std::clamp((640 + longer - 1) / longer, 1u, 8u);
}

Canvas event_map_canvas(SensorSize sensor, std::span<const float> event_map, uint32_t scale) {
  const size_t pixels = size_t{sensor.width} * sensor.height;
  if (event_map.size() != pixels)
    throw std::invalid_argument("event map canvas: " + std::to_string(event_map.size()) + " values for a " +
                                std::to_string(sensor.width) + "x" + std::to_string(sensor.height) + " sensor");
  if (scale == 0) throw std::invalid_argument("event map canvas: scale is 0");
  Canvas canvas(sensor, scale);
  const float norm = robust_signed_scale(event_map);
  for (uint32_t y = 0; y < sensor.height; ++y)
    for (uint32_t x = 0; x < sensor.width; ++x) {
      const float e = event_map[size_t{y} * sensor.width + x];
      const float a = std::isfinite(e) ? std::min(1.0f, std::fabs(e) / norm) : 0.0f;
      const float g = 0.08f + 0.42f * a;  // dark, so that the overlays stand out
      for (uint32_t j = 0; j < scale; ++j)
        for (uint32_t i = 0; i < scale; ++i) canvas.blend(int64_t{x} * scale + i, int64_t{y} * scale + j, {g, g, g});
    }
  return canvas;
}

Rgb level_colour(uint32_t level) {
  static constexpr Rgb colours[] = {{1.0f, 0.9f, 0.1f}, {0.1f, 0.9f, 1.0f}, {1.0f, 0.2f, 1.0f}, {1.0f, 0.55f, 0.1f}};
  return colours[level % 4];
}

namespace {

void fill_sensor_pixel(Canvas& canvas, const Eigen::Vector2d& p, const Rgb& colour, float alpha) {
  const int64_t x = std::llround(p.x()), y = std::llround(p.y());
  for (uint32_t j = 0; j < canvas.scale; ++j)
    for (uint32_t i = 0; i < canvas.scale; ++i) canvas.blend(x * canvas.scale + i, y * canvas.scale + j, colour, alpha);
}

}  // namespace

void draw_edge_points(Canvas& canvas, std::span<const EdgePoint> points, double normal_length, uint32_t normal_spacing) {
  const uint32_t spacing = std::max(1u, normal_spacing);
  const uint32_t cells_x = (canvas.width / canvas.scale + spacing - 1) / spacing;
  const uint32_t cells_y = (canvas.height / canvas.scale + spacing - 1) / spacing;
  std::vector<uint8_t> taken(size_t{cells_x} * cells_y, 0);
  for (const EdgePoint& p : points) fill_sensor_pixel(canvas, p.position, {0.1f, 0.85f, 0.2f}, 0.8f);
  for (const EdgePoint& p : points) {
    if (p.position.x() < 0 || p.position.y() < 0) continue;
    const size_t cx = size_t(p.position.x()) / spacing, cy = size_t(p.position.y()) / spacing;
    if (cx >= cells_x || cy >= cells_y || taken[cy * cells_x + cx]) continue;
    taken[cy * cells_x + cx] = 1;
    canvas.line(p.position, p.position + normal_length * p.normal, {1.0f, 0.9f, 0.1f});
  }
}

void draw_quadtree(Canvas& canvas, std::span<const EdgePoint> points, std::span<const EdgeGaussian2D> gaussians,
                   uint32_t tile_size) {
  for (const EdgePoint& p : points) fill_sensor_pixel(canvas, p.position, {0.1f, 0.85f, 0.2f}, 0.4f);
  const uint32_t w = canvas.width / canvas.scale, h = canvas.height / canvas.scale;
  if (tile_size > 0)
    for (uint32_t y = 0; y < h; y += tile_size)
      for (uint32_t x = 0; x < w; x += tile_size)
        canvas.rectangle(x, y, std::min(tile_size, w - x), std::min(tile_size, h - y), {0.5f, 0.5f, 0.5f}, 0.5f);
  for (const EdgeGaussian2D& g : gaussians)
    canvas.rectangle(g.tile_x, g.tile_y, g.tile_width, g.tile_height, level_colour(g.level));
}

void draw_edge_gaussians(Canvas& canvas, std::span<const EdgeGaussian2D> gaussians, double k, double normal_length) {
  for (const EdgeGaussian2D& g : gaussians)
    canvas.ellipse(g.mean, g.tangent, g.sigma_tangent, g.sigma_normal, k, level_colour(g.level));
  for (const EdgeGaussian2D& g : gaussians) {
    canvas.line(g.mean, g.mean + normal_length * g.normal, {1.0f, 1.0f, 1.0f}, 0.8f);
    canvas.dot(g.mean, 1, {1.0f, 1.0f, 1.0f});
  }
}

}  // namespace e2egs::host
