#pragma once
// Inspection pictures of the edge-guided initialisation (paper Sec. 3.3), drawn over an event map
// with plain raster operations: edge points with their normals, the quadtree tiles, and the 2D
// edge Gaussians as ellipses. The result is an RGB float image for host::write_image.
//
// Geometry: the canvas is the sensor enlarged by an integer `scale`, so that one-pixel features
// stay visible. Sensor coordinates are pixel centres (OpenCV, as everywhere in host/edges/): the
// sensor pixel (x, y) covers [x - 0.5, x + 0.5) x [y - 0.5, y + 0.5) and becomes the scale x scale
// block of canvas pixels starting at (x scale, y scale); a sensor point p lands at canvas
// (p + 0.5) scale - 0.5, and canvas pixel (i, j) stands for sensor point ((i + 0.5) / scale - 0.5,
// (j + 0.5) / scale - 0.5).
//
// Colours: the event map in grey (dark where nothing fired, brighter with |E|, normalised to the
// 99th percentile of |E| as the event-map PNGs are), overlays in saturated colours; quadtree
// levels 0, 1, 2, 3, ... in yellow, cyan, magenta, orange (then repeating) in both the tile and
// the ellipse pictures, so a tile and the Gaussian it made share a colour.

#include "host/edges/edge_gaussians_2d.hpp"
#include "host/events/event_stream.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

using Rgb = std::array<float, 3>;

struct Canvas {
  uint32_t width = 0;   // canvas pixels: sensor width * scale
  uint32_t height = 0;
  uint32_t scale = 1;
  std::vector<float> rgb;  // row-major, 3 floats per pixel, in [0, 1]

  Canvas() = default;
  Canvas(SensorSize sensor, uint32_t scale, Rgb fill = {0, 0, 0});

  Eigen::Vector2d to_canvas(const Eigen::Vector2d& sensor) const;
  Eigen::Vector2d to_sensor(uint32_t i, uint32_t j) const;  // the sensor point canvas pixel (i, j) stands for

  // Mixes `colour` into canvas pixel (i, j) with weight alpha; outside the canvas: nothing.
  void blend(int64_t i, int64_t j, const Rgb& colour, float alpha = 1.0f);
  Rgb at(uint32_t i, uint32_t j) const;

  // The rest take sensor coordinates and draw one-canvas-pixel strokes.
  void line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Rgb& colour, float alpha = 1.0f);
  // Square dot of (2 radius + 1) canvas pixels around p.
  void dot(const Eigen::Vector2d& p, uint32_t radius, const Rgb& colour);
  // Outline of the sensor pixels [x0, x0 + w) x [y0, y0 + h): the canvas pixels on the block's rim.
  void rectangle(uint32_t x0, uint32_t y0, uint32_t w, uint32_t h, const Rgb& colour, float alpha = 1.0f);
  // The contour {p : (p - mean)^T Sigma^-1 (p - mean) = k^2} of the Gaussian with standard
  // deviations sigma_u along the unit axis u and sigma_v along the perpendicular axis v: the
  // points mean + k (sigma_u cos a u + sigma_v sin a v), sampled densely enough in a that
  // consecutive samples land within half a canvas pixel of each other, each filling the canvas
  // pixel it falls in (so the stroke is closed and one to two canvas pixels wide).
  void ellipse(const Eigen::Vector2d& mean, const Eigen::Vector2d& u, double sigma_u, double sigma_v, double k,
               const Rgb& colour);
};

// The enlargement that brings the sensor's longer side to at least 640 canvas pixels (1 when it is
// that long already), at most 8.
uint32_t inspection_scale(SensorSize sensor);

// The event map E (one value per sensor pixel) as the grey background described above. Throws
// std::invalid_argument when E does not hold width * height values or scale is 0.
Canvas event_map_canvas(SensorSize sensor, std::span<const float> event_map, uint32_t scale);

// Quadtree level colours (see above).
Rgb level_colour(uint32_t level);

// Every edge point as a green sensor pixel block; the normals, as yellow segments of
// normal_length sensor pixels from the point, of one point per normal_spacing x normal_spacing
// cell of the sensor (the first in row-major order), so that they do not cover each other.
void draw_edge_points(Canvas& canvas, std::span<const EdgePoint> points, double normal_length = 4.0,
                      uint32_t normal_spacing = 4);

// The top-level s x s grid in dim grey, then the tile of every 2D edge Gaussian in its level's
// colour, and the edge points faintly under them.
void draw_quadtree(Canvas& canvas, std::span<const EdgePoint> points, std::span<const EdgeGaussian2D> gaussians,
                   uint32_t tile_size);

// Each 2D edge Gaussian as its k-sigma ellipse (k = 2 by default: 86% of its mass inside) in its
// level's colour, its centre as a white dot and its normal as a white segment of normal_length
// sensor pixels from the centre (the ellipse is often too thin across to show which way it faces).
void draw_edge_gaussians(Canvas& canvas, std::span<const EdgeGaussian2D> gaussians, double k = 2.0,
                         double normal_length = 3.0);

}  // namespace e2egs::host
