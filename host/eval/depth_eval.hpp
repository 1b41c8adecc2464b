#pragma once
// Rendered depth against ground-truth depth frames: both listed in images.txt-layout files
// (frame_list.hpp; `e2egs render --depth` writes depth.txt beside its depth_*.exr, the simulator
// writes depth.txt beside depth/*.exr), paired by nearest timestamp as renders are (image_eval.hpp).
//
// A pose-free reconstruction has no metric scale, so each frame is scored twice: at the scale the
// caller gives (the trajectory's Sim(3) scale puts the map in the ground truth's units) and at the
// frame's own best scale (the median ratio of true to rendered depth), which measures the map's
// relative structure alone. A fronto-parallel plane at the frame's median true depth is scored
// too, as the reference a map's depth has to beat to carry any structure. A pixel counts where
// both depths are finite and positive (a render writes 0 where nothing was hit).

#include <cstddef>
#include <filesystem>
#include <vector>

namespace e2egs::host {

struct DepthFrameScore {
  double t_render = 0.0, t_groundtruth = 0.0;
  std::filesystem::path render, groundtruth;
  size_t pixels = 0;                   // compared
  double median_relative_error = 0.0;  // median |s d / d_true - 1|, s the caller's scale
  double best_scale = 0.0;             // median of d_true / d
  double median_relative_error_best = 0.0;  // the same at best_scale
  double plane_median_relative_error = 0.0;  // a plane at the median d_true
  double inverse_depth_correlation = 0.0;    // Pearson, of 1/d against 1/d_true; 0 where either is constant
};

struct DepthEvaluation {
  size_t renders = 0, groundtruth_frames = 0;  // listed
  size_t matched = 0;                          // pairs with at least one pixel compared
  double scale = 1.0;
  // Means over the matched frames.
  double median_relative_error = 0.0, median_relative_error_best = 0.0, plane_median_relative_error = 0.0;
  double inverse_depth_correlation = 0.0;
  std::vector<DepthFrameScore> frames;  // in time order
};

// Throws InputError: a list or image that cannot be read (named), a scale that is not positive and
// finite, a depth image with more than one channel or whose size differs from its pair's (both
// files and list lines named), no pair within max_dt, or no pair with a pixel to compare.
DepthEvaluation evaluate_depths(const std::filesystem::path& render_list, const std::filesystem::path& frame_list,
                                double scale = 1.0, double max_dt = 0.01);

}  // namespace e2egs::host
