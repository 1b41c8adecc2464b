#pragma once
// Renders against ground-truth frames: both listed in images.txt files (frame_list.hpp), paired by
// nearest timestamp as trajectories are (evo's association, |dt| <= max_dt), scored with the
// metrics of image_metrics.hpp. Raw and colour-corrected scores are both reported: the raw ones
// show how well absolute brightness was recovered, the corrected ones compare with EventNeRF and
// the systems that follow it.
//
// Images are clamped to [0, 1]. A pair whose channel counts differ (a grayscale render and an RGB
// frame) is compared in grayscale (Rec. 601 luma). The colour correction is one fit over all
// pairs, so images are read twice (once to fit, once to score) rather than held in memory.

#include "host/eval/image_metrics.hpp"

#include <cstddef>
#include <filesystem>
#include <vector>

namespace e2egs::host {

struct FrameScore {
  double t_render = 0.0, t_groundtruth = 0.0;
  std::filesystem::path render, groundtruth;
  double psnr = 0.0, psnr_corrected = 0.0;
  double ssim = 0.0, ssim_corrected = 0.0;
};

struct ImageEvaluation {
  size_t renders = 0, groundtruth_frames = 0;  // listed
  size_t matched = 0;
  ColourCorrection correction;
  // Means over the matched frames (PSNR averaged in dB, per frame, as NeRF evaluations do).
  double psnr = 0.0, psnr_corrected = 0.0;
  double ssim = 0.0, ssim_corrected = 0.0;
  std::vector<FrameScore> frames;  // in time order
};

// Throws InputError: a list or image that cannot be read (named), no pair within max_dt (with the
// counts and time spans), images of a pair that differ in size or are smaller than the 11x11 SSIM
// window (both files and list lines named).
ImageEvaluation evaluate_renders(const std::filesystem::path& render_list, const std::filesystem::path& frame_list,
                                 double max_dt = 0.01);

}  // namespace e2egs::host
