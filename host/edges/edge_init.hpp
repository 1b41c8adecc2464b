#pragma once
// Edge-guided initialisation of the 3D Gaussians (paper Sec. 3.3).
//
//   1. Edge points: pixels with M > edge_threshold; PCA normals (k nearest neighbours); the
//      quadtree groups them into N_g 2D edge Gaussians (edge_gaussians_2d.hpp).
//   2. Budget: N_edge = floor(r_edge N_total), N_random = N_total - N_edge.
//      n_d = floor(N_edge / N_g) depths per edge Gaussian; the remaining N_edge - n_d N_g (< N_g)
//      go one each to the 2D Gaussians with the most points (ties: quadtree order), so exactly
//      N_edge edge Gaussians are made. When N_edge < N_g that is the rule "the N_edge Gaussians
//      with the most points, one depth each"; when it divides evenly, every one gets n_d.
//   3. Depths by inverse-depth sampling d = 1 / (1/d_max + u (1/d_min - 1/d_max)), u ~ U[0, 1):
//      uniform in 1/d, so P(D <= d) = (1/d_min - 1/d) / (1/d_min - 1/d_max) on [d_min, d_max].
//      X_c = d K^-1 [x, 1]^T (d is the z-depth), X_w = T_world_camera X_c.
//   4. Shape of an edge Gaussian at depth d: with the 2D tangent t, a = (t_x / fx, t_y / fy, 0)
//      is the camera-frame direction of a step along t. Axes: r = the unit viewing ray, t3 = a
//      made orthogonal to r, n3 = r x t3, rotation R_c = [t3 n3 r] (det +1), R_w = R_wc R_c.
//      Scales: with J the pinhole Jacobian d pixel / d X at the mean, sigma_tangent / |J t3| along
//      t3 and sigma_normal / |J n3| along n3, so each axis projects to the 2D Gaussian's standard
//      deviation (sigma d / f at the image centre) whatever the depth; J t3 is along t exactly.
//      Along the ray the same as along n3: a thin rod along the edge, round in cross-section, so
//      it stays thin when seen from the neighbouring viewpoints of the trajectory.
//   5. Random Gaussians: a pixel drawn uniformly among the non-edge pixels (M <= edge_threshold;
//      all pixels when there are none), plus a uniform jitter in [-0.5, 0.5)^2 inside it so that
//      repeated draws do not stack on one ray; depth drawn the same way. Isotropic, scale
//      (sqrt(A) / 2) d / sqrt(fx fy), A = non-edge pixels / N_random the image area each one
//      stands for, so neighbouring footprints touch; axes along the camera's (isotropic anyway).
//   6. Every Gaussian: opacity logit = log(o / (1 - o)), o = opacity (0.1); f_dc = dc (0).
// No edge points (or no 2D Gaussians): all N_total are random and no_edges is set.
//
// Random numbers: one std::mt19937_64 seeded with `seed`, drawn for the edge depths (in 2D
// Gaussian order) and then the random Gaussians; u = (draw >> 11) 2^-53, index draws by
// rejection, so results are the same on every standard library.

#include "host/camera/camera_model.hpp"
#include "host/edges/edge_gaussians_2d.hpp"
#include "host/edges/image_ops.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace e2egs::host {

struct EdgeInitParams {
  uint32_t total = 20000;          // N_total
  double edge_ratio = 0.3;         // r_edge in [0, 1]
  double edge_threshold = 0.5;     // a pixel is an edge point when M > this
  uint32_t neighbours = 8;         // k of the PCA neighbourhood
  uint32_t tile_size = 32;         // s
  double angle_threshold_deg = 10; // theta
  uint32_t max_depth = 3;          // D
  double depth_min = 0.5;          // d_min, scene units (metres for the datasets)
  double depth_max = 6.0;          // d_max
  double opacity = 0.1;            // initial opacity in (0, 1)
  double dc = 0.0;                 // initial f_dc (grey 0.5 after the SH constant)
  uint64_t seed = 1;
};

// Structure of arrays, i-th Gaussian at [i * 3 + c] / [i * 4 + c]; edge Gaussians first.
struct GaussianInit {
  std::vector<float> means;           // world frame
  std::vector<float> log_scales;      // along the rotation's columns
  std::vector<float> rotations;       // unit quaternions w, x, y, z (w >= 0), camera axes to world
  std::vector<float> opacity_logits;
  std::vector<float> f_dc;
  std::vector<int32_t> source;        // index of the 2D edge Gaussian, -1 for a random one
  std::vector<float> depths;          // the sampled camera z-depth of each Gaussian

  std::vector<EdgePoint> points;              // for inspection
  std::vector<EdgeGaussian2D> edge_gaussians; // the N_g 2D edge Gaussians
  size_t edge_budget = 0;          // N_edge = floor(r_edge N_total)
  size_t depths_per_gaussian = 0;  // n_d = floor(N_edge / N_g) (0 without edges)
  size_t edge_count = 0;           // 3D edge Gaussians made: N_edge, or 0 without edges
  size_t random_count = 0;         // N_total - edge_count
  bool no_edges = false;           // warning: the edge map had no edge point

  size_t size() const noexcept { return opacity_logits.size(); }
};

// `edge_map` is M (values in [0, 1]) with the size of `intrinsics`. Throws std::invalid_argument
// for a size mismatch or a zero size, bad intrinsics, d_min <= 0 or d_max <= d_min, r_edge outside
// [0, 1], opacity outside (0, 1), a zero k or tile size, or a non-positive theta.
GaussianInit edge_guided_init(const ScalarMap& edge_map, const PinholeIntrinsics& intrinsics,
                              const Eigen::Isometry3d& T_world_camera, const EdgeInitParams& params = {});

// d = 1 / (1/d_max + u (1/d_min - 1/d_max)), one u drawn from `rng` as above.
double sample_inverse_depth(std::mt19937_64& rng, double depth_min, double depth_max);
// Its CDF, (1/d_min - 1/d) / (1/d_min - 1/d_max), clamped to [0, 1] outside [d_min, d_max].
double inverse_depth_cdf(double depth, double depth_min, double depth_max);

}  // namespace e2egs::host
