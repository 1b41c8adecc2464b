#pragma once
// Depth of a reference view from events and known camera poses, by space sweep (EMVS: Rebecq,
// Gallego, Mueggler, Scaramuzza, IJCV 2018): every event's viewing ray votes into a disparity
// space image (DSI) of the reference view, planes uniform in inverse depth; where the rays of
// one scene edge cross, the votes pile up, so each pixel's depth is the plane of most votes and
// its confidence that count. Needs parallax: under a pure rotation every plane gets the same
// votes, which the peak-to-mean test below rejects.

#include "host/events/event_stream.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/pipeline/scene_init.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <vector>

namespace e2egs::host::pipeline {

struct EventDepthSettings {
  double depth_min = 0.5, depth_max = 6.0;  // the DSI's depth range (planes uniform in 1 / depth)
  uint32_t planes = 64;
  // A pixel's depth is kept when its vote count is at least this fraction of the image's
  // highest, at least `min_peak_ratio` times its mean over the planes (a depth stands out), and
  // above `local_margin` times its neighbourhood's mean (a box of 2 radius + 1: a ridge).
  double min_confidence = 0.2;
  double min_peak_ratio = 1.5;
  uint32_t local_radius = 3;
  double local_margin = 1.0;
  uint32_t median_radius = 1;  // the kept depths are median-filtered over (2 r + 1)^2 (0: off)
  // A pixel without a depth within this many pixels (a box) of kept ones takes the median of
  // their depths (0: off); counted in pixels_filled, not pixels_kept.
  uint32_t fill_radius = 0;
  uint32_t event_stride = 1;   // every this many-th event votes (a cheaper sweep for a search)
  bool depth_map = true;       // false: votes and focus only (a motion search needs no depth)
  // Threads that share out the planes (0: one per core, at most 8); the result does not depend on it.
  uint32_t threads = 0;
};

struct EventDepthResult {
  DepthImage depth;        // <= 0 where no depth was kept (empty without depth_map)
  std::vector<float> votes;  // the winning plane's vote count per pixel
  size_t events_used = 0;    // events whose ray met at least one plane inside the image
  size_t pixels_kept = 0;
  size_t pixels_filled = 0;  // given a depth by fill_radius
  // How tightly the rays meet: sum of votes^2 / sum of votes over the per-pixel maxima (the
  // vote-weighted mean count of a pixel's best plane). Higher when the poses are right.
  double focus = 0.0;
};

// `pose_at(t)` gives the world-to-camera pose at an event time; the DSI lives in the reference
// view T_cw_reference. Events [first, last) of the stream are used. Throws std::invalid_argument
// for an empty camera, fewer than two planes or a depth range that is not 0 < min < max.
EventDepthResult event_depth(const EventStream& events, size_t first, size_t last, const PinholeCamera& camera,
                             const std::function<Eigen::Isometry3d(double)>& pose_at,
                             const Eigen::Isometry3d& T_cw_reference, const EventDepthSettings& settings);

}  // namespace e2egs::host::pipeline
