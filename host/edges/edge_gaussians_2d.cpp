#include "host/edges/edge_gaussians_2d.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace e2egs::host {

namespace {

// nanoflann's dataset interface over a span of 2D points.
struct PointCloud2D {
  std::span<const Eigen::Vector2d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return points[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;  // let nanoflann compute it
  }
};
using KdTree2D = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud2D>,
                                                     PointCloud2D, 2, uint32_t>;

// Angle in [0, pi) of an axial direction.
double axial_angle(const Eigen::Vector2d& v) {
  double a = std::atan2(v.y(), v.x());
  if (a < 0.0) a += std::numbers::pi;
  if (a >= std::numbers::pi) a -= std::numbers::pi;
  return a;
}

Eigen::Vector2d unit(double angle) { return {std::cos(angle), std::sin(angle)}; }
Eigen::Vector2d tangent_of(const Eigen::Vector2d& normal) { return {normal.y(), -normal.x()}; }

struct Tile {
  uint32_t x, y, w, h, level;
};

class Quadtree {
 public:
  Quadtree(std::span<const EdgePoint> points, const QuadtreeParams& params) : points_(points), params_(params) {}

  void visit(const Tile& tile, const std::vector<uint32_t>& members) {
    if (members.empty()) return;
    std::vector<double> angles;
    for (uint32_t i : members) angles.push_back(axial_angle(points_[i].normal));
    const AxialStatistics stats = axial_statistics(angles);
    const bool consistent = members.size() == 1 || stats.deviation < params_.max_angle_std;
    const bool can_split = tile.level < params_.max_depth && (tile.w > 1 || tile.h > 1);
    if (consistent || !can_split) {
      emit(tile, members, stats);
      return;
    }
    const uint32_t wl = (tile.w + 1) / 2, hl = (tile.h + 1) / 2;
    const uint32_t xs[2] = {tile.x, tile.x + wl}, ws[2] = {wl, tile.w - wl};
    const uint32_t ys[2] = {tile.y, tile.y + hl}, hs[2] = {hl, tile.h - hl};
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        if (ws[i] == 0 || hs[j] == 0) continue;
        const Tile child{xs[i], ys[j], ws[i], hs[j], tile.level + 1};
        visit(child, inside(child, members));
      }
  }

  std::vector<uint32_t> inside(const Tile& t, const std::vector<uint32_t>& members) const {
    std::vector<uint32_t> out;
    for (uint32_t i : members) {
      const Eigen::Vector2d& p = points_[i].position;
      if (p.x() >= t.x && p.x() < double(t.x) + t.w && p.y() >= t.y && p.y() < double(t.y) + t.h) out.push_back(i);
    }
    return out;
  }

  std::vector<EdgeGaussian2D> result;

 private:
  void emit(const Tile& tile, const std::vector<uint32_t>& members, const AxialStatistics& stats) {
    EdgeGaussian2D g;
    g.mean = Eigen::Vector2d::Zero();
    for (uint32_t i : members) g.mean += points_[i].position;
    g.mean /= double(members.size());
    g.normal = members.size() == 1 ? points_[members[0]].normal : unit(stats.mean);
    g.tangent = tangent_of(g.normal);
    double st = 0.0, sn = 0.0;
    for (uint32_t i : members) {
      const Eigen::Vector2d d = points_[i].position - g.mean;
      st += d.dot(g.tangent) * d.dot(g.tangent);
      sn += d.dot(g.normal) * d.dot(g.normal);
    }
    g.sigma_tangent = std::sqrt(st / members.size() + 1.0 / 12.0);
    g.sigma_normal = std::sqrt(sn / members.size() + 1.0 / 12.0);
    g.angle_std = members.size() == 1 ? 0.0 : stats.deviation;
    g.points = static_cast<uint32_t>(members.size());
    g.level = tile.level;
    g.tile_x = tile.x;
    g.tile_y = tile.y;
    g.tile_width = tile.w;
    g.tile_height = tile.h;
    result.push_back(g);
  }

  std::span<const EdgePoint> points_;
  QuadtreeParams params_;
};

}  // namespace

std::vector<Eigen::Vector2d> edge_pixels(const ScalarMap& map, double threshold) {
  std::vector<Eigen::Vector2d> out;
  for (uint32_t y = 0; y < map.height; ++y)
    for (uint32_t x = 0; x < map.width; ++x)
      if (map.at(x, y) > threshold) out.emplace_back(x, y);
  return out;
}

std::vector<EdgePoint> estimate_edge_normals(std::span<const Eigen::Vector2d> points, uint32_t k) {
  std::vector<EdgePoint> out(points.size());
  if (points.empty()) return out;
  const PointCloud2D cloud{points};
  const KdTree2D tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const size_t wanted = std::min<size_t>(size_t{k} + 1, points.size());  // the point itself first
  std::vector<uint32_t> index(wanted);
  std::vector<double> dist2(wanted);
  for (size_t i = 0; i < points.size(); ++i) {
    out[i].position = points[i];
    const size_t found = tree.knnSearch(points[i].data(), wanted, index.data(), dist2.data());
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (size_t j = 0; j < found; ++j) mean += points[index[j]];
    mean /= double(found);
    double cxx = 0.0, cxy = 0.0, cyy = 0.0;
    for (size_t j = 0; j < found; ++j) {
      const Eigen::Vector2d d = points[index[j]] - mean;
      cxx += d.x() * d.x();
      cxy += d.x() * d.y();
      cyy += d.y() * d.y();
    }
    if (found < 2) {  // a lone point (or k = 0): no direction, the documented default
      out[i].tangent = {1.0, 0.0};
      out[i].normal = {0.0, 1.0};
      continue;
    }
    const double alpha = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
    const Eigen::Vector2d normal = unit(axial_angle(unit(alpha + 0.5 * std::numbers::pi)));
    out[i].normal = normal;
    out[i].tangent = tangent_of(normal);
  }
  return out;
}

AxialStatistics axial_statistics(std::span<const double> angles) {
  if (angles.empty()) return {};
  std::complex<double> z = 0.0;
  for (double a : angles) z += std::polar(1.0, 2.0 * a);
  z /= double(angles.size());
  // Below 1e-12, R is rounding noise of an exactly cancelling set: treat it as 0.
  const double R = std::min(1.0, std::abs(z));
  AxialStatistics s;
  s.mean = 0.5 * std::arg(z);
  if (s.mean < 0.0) s.mean += std::numbers::pi;
  s.deviation = R < 1e-12 ? std::numeric_limits<double>::infinity() : 0.5 * std::sqrt(-2.0 * std::log(R));
  return s;
}

std::vector<EdgeGaussian2D> fit_edge_gaussians(std::span<const EdgePoint> points, uint32_t width, uint32_t height,
                                               const QuadtreeParams& params) {
  if (width == 0 || height == 0) throw std::invalid_argument("fit_edge_gaussians: image size is zero");
  if (params.tile_size == 0) throw std::invalid_argument("fit_edge_gaussians: tile size is 0");
  if (!(params.max_angle_std > 0.0)) throw std::invalid_argument("fit_edge_gaussians: theta must be > 0");
  // Bin the points into the top-level tiles once; points outside the image are ignored.
  const uint32_t s = params.tile_size;
  const uint32_t columns = (width + s - 1) / s, rows = (height + s - 1) / s;
  std::vector<std::vector<uint32_t>> bins(size_t{columns} * rows);
  for (uint32_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& p = points[i].position;
    if (!(p.x() >= 0.0 && p.x() < width && p.y() >= 0.0 && p.y() < height)) continue;
    bins[size_t(p.y() / s) * columns + size_t(p.x() / s)].push_back(i);
  }
  Quadtree tree(points, params);
  for (uint32_t row = 0; row < rows; ++row)
    for (uint32_t column = 0; column < columns; ++column) {
      const uint32_t x = column * s, y = row * s;
      tree.visit({x, y, std::min(s, width - x), std::min(s, height - y), 0}, bins[size_t{row} * columns + column]);
    }
  return std::move(tree.result);
}

}  // namespace e2egs::host
