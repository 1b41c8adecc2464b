#pragma once
// Edge quality against a simulator frame: ground-truth edges and tolerant precision / recall / F1.
//
// Ground truth (ground_truth_edges) is the union of
//   - depth discontinuities: for every pair of 4-neighbours a, b with valid depths (finite, > 0),
//     |d_a - d_b| / min(d_a, d_b) > depth_jump marks both pixels (the occluding and the occluded
//     side both fire events when the boundary moves);
//   - strong log-intensity gradients: L = log(log_epsilon + I), Sobel with a replicated border and
//     divided by 8, so the magnitude reads as the change of L per pixel; |grad L| > log_gradient
//     marks the pixel. The default 0.2 is one event of contrast 0.2 per pixel of image motion,
//     i.e. a gradient an event camera sees at any speed that moves the edge a pixel per window.
// Either source may be left out (an empty span); not both.
//
// Scoring (score_edges) uses a tolerance of t pixels in the Chebyshev (square) distance, the
// "dilated by the tolerance" rule applied to each side in turn:
//   precision = |predicted pixels with a GT pixel within t| / |predicted|
//   recall    = |GT pixels with a predicted pixel within t|  / |GT|
//   F1        = 2 P R / (P + R)
// Dilating the GT for precision only, and the prediction for recall only, keeps a thin prediction
// from being penalised against a thickened GT (and vice versa). Conventions for empty sets: an
// empty prediction has precision 1, an empty GT has recall 1, and F1 is 0 when P + R = 0.

#include "host/edges/image_ops.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace e2egs::host {

struct EdgeGroundTruthParams {
  double depth_jump = 0.05;    // relative depth step between 4-neighbours
  double log_gradient = 0.2;   // |grad log I| per pixel, I in [0, 1]
  double log_epsilon = 1e-3;   // L = log(eps + I), as ESIM
};

// `depth` and `intensity` are width * height row-major, or empty to leave that source out.
// Throws std::invalid_argument for a zero size, both sources empty, a wrong size or bad params.
BinaryMask ground_truth_edges(uint32_t width, uint32_t height, std::span<const float> depth,
                              std::span<const float> intensity, const EdgeGroundTruthParams& params = {});

struct EdgeScores {
  size_t predicted = 0;             // |predicted|
  size_t ground_truth = 0;          // |GT|
  size_t correct_predicted = 0;     // predicted pixels with GT within the tolerance
  size_t recalled_ground_truth = 0; // GT pixels with a prediction within the tolerance
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
};

// Throws std::invalid_argument when the masks differ in size.
EdgeScores score_edges(const BinaryMask& predicted, const BinaryMask& truth, uint32_t tolerance = 2);

}  // namespace e2egs::host
