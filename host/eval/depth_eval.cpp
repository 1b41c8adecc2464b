#include "host/eval/depth_eval.hpp"

#include "host/eval/frame_list.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace e2egs::host {
namespace {

Image read_depth(const std::filesystem::path& list, const ListedFrame& frame) {
  Image image = read_image(frame.path);
  if (image.size.channels != 1)
    throw InputError(fmt::format("depth {} has {} channels, not one", where_listed(list, frame), image.size.channels));
  return image;
}

double median(std::vector<double> v) {
  const auto middle = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), middle, v.end());
  if (v.size() % 2) return *middle;
  return 0.5 * (*middle + *std::max_element(v.begin(), middle));
}

double median_relative_error(const std::vector<double>& estimate, const std::vector<double>& truth, double scale) {
  std::vector<double> e(estimate.size());
  for (size_t i = 0; i < e.size(); ++i) e[i] = std::abs(scale * estimate[i] / truth[i] - 1.0);
  return median(std::move(e));
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= double(a.size()), mb /= double(b.size());
  double ab = 0, aa = 0, bb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ab += (a[i] - ma) * (b[i] - mb);
    aa += (a[i] - ma) * (a[i] - ma);
    bb += (b[i] - mb) * (b[i] - mb);
  }
  return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0.0;
}

// Scores one pair; pixels == 0 where no pixel holds both depths.
DepthFrameScore score(const Image& render, const Image& truth, double scale) {
  std::vector<double> d, d_true;
  for (size_t p = 0; p < render.pixels.size(); ++p) {
    const double a = render.pixels[p], b = truth.pixels[p];
    if (std::isfinite(a) && std::isfinite(b) && a > 0 && b > 0) d.push_back(a), d_true.push_back(b);
  }
  DepthFrameScore s;
  s.pixels = d.size();
  if (d.empty()) return s;
  std::vector<double> ratio(d.size()), inverse(d.size()), inverse_true(d.size());
  for (size_t i = 0; i < d.size(); ++i)
    ratio[i] = d_true[i] / d[i], inverse[i] = 1 / d[i], inverse_true[i] = 1 / d_true[i];
  s.median_relative_error = median_relative_error(d, d_true, scale);
  s.best_scale = median(std::move(ratio));
  s.median_relative_error_best = median_relative_error(d, d_true, s.best_scale);
  const std::vector<double> plane(d.size(), median(d_true));
  s.plane_median_relative_error = median_relative_error(plane, d_true, 1.0);
  s.inverse_depth_correlation = correlation(inverse, inverse_true);
  return s;
}

}  // namespace

DepthEvaluation evaluate_depths(const std::filesystem::path& render_list, const std::filesystem::path& frame_list,
                                double scale, double max_dt) {
  if (!(scale > 0.0 && std::isfinite(scale)))
    throw InputError(fmt::format("the depth scale must be positive and finite, got {}", scale));
  if (!(max_dt >= 0.0)) throw InputError(fmt::format("max_dt must be >= 0, got {}", max_dt));
  const std::vector<ListedFrame> renders = read_frame_list(render_list);
  const std::vector<ListedFrame> frames = read_frame_list(frame_list);
  const auto pairs = associate_frames(frames, renders, max_dt);
  if (pairs.empty())
    throw InputError(fmt::format("no depth render in {} lies within max_dt = {} s of a ground-truth depth in {}",
                                 render_list.string(), max_dt, frame_list.string()));

  DepthEvaluation e;
  e.renders = renders.size();
  e.groundtruth_frames = frames.size();
  e.scale = scale;
  for (const auto& [g, r] : pairs) {
    const Image render = read_depth(render_list, renders[r]), truth = read_depth(frame_list, frames[g]);
    if (render.size.width != truth.size.width || render.size.height != truth.size.height)
      throw InputError(fmt::format("depth {} is {}x{} but ground truth {} is {}x{}",
                                   where_listed(render_list, renders[r]), render.size.width, render.size.height,
                                   where_listed(frame_list, frames[g]), truth.size.width, truth.size.height));
    DepthFrameScore s = score(render, truth, scale);
    if (s.pixels == 0) continue;
    s.t_render = renders[r].t;
    s.t_groundtruth = frames[g].t;
    s.render = renders[r].path;
    s.groundtruth = frames[g].path;
    e.frames.push_back(std::move(s));
  }
  if (e.frames.empty())
    throw InputError(fmt::format("no pixel holds a positive depth in both a render of {} and its ground truth in {}",
                                 render_list.string(), frame_list.string()));
  e.matched = e.frames.size();
  auto mean_of = [&](double DepthFrameScore::*score) {
    double sum = 0.0;
    for (const DepthFrameScore& s : e.frames) sum += s.*score;
    return sum / double(e.matched);
  };
  e.median_relative_error = mean_of(&DepthFrameScore::median_relative_error);
  e.median_relative_error_best = mean_of(&DepthFrameScore::median_relative_error_best);
  e.plane_median_relative_error = mean_of(&DepthFrameScore::plane_median_relative_error);
  e.inverse_depth_correlation = mean_of(&DepthFrameScore::inverse_depth_correlation);
  return e;
}

}  // namespace e2egs::host
