#pragma once
// Edge map from patch-based temporal coherence (paper Sec. 3.2), the double-precision CPU
// reference the GPU kernels are tested against.
//
// From T consecutive event maps E_1..E_T:
//   1. B_t = G_sigma * E_t             separable Gaussian, radius ceil(3 sigma), zero padding
//   2. D_t = |B_t - B_{t-1}|, t = 2..T
//   3. p x p patches at stride max(1, round(p (1 - rho))) from 0; along each axis one more patch
//      is aligned to the far border when the stride grid does not end there, so every pixel lies in
//      at least one patch. Patch score C(P) = max_t Var(D_t(P)), population variance over p*p;
//      patch peak max over P of R, R(x) = max_t D_t(x) the strongest temporal difference at x.
//   4. tau from the logarithms of the positive patch scores, tau = exp(that); P is an edge patch
//      when C(P) > tau (a zero score never is). Default rule (OtsuNoiseFloor): with the noise floor
//      of log C, mode m = half-sample mode and spread s = 1.4826 * median(m - log C) over the
//      scores at or below m, log tau = min(max(Otsu(log C), m), m + noise_k * s). Also: Otsu
//      alone, or median + k * MAD.
//   5. Per-pixel refinement inside the edge patches: R(x) set to 0 unless it exceeds the pixel
//      gate g = pixel_k * median of the peaks of the quiet background patches (not edge patches,
//      0 < C <= exp(m)), and M_raw(x) = max over the edge patches P containing x of
//      R(x) / sqrt(C(P)) (0 if none), divided by max M_raw.
//   6. Post-processing (see postprocess_edge_map): S = G_sigma_post * M_raw; Otsu threshold on the
//      non-zero values of S; closing of the kept support; M = S on it, normalised to [0, 1].
//
// Why the patch threshold works on log C: Var(D) grows with the square of the event density, so
// on a real scene the scores span orders of magnitude (a dense glyph poster against a weak edge on
// a plain wall), and Otsu on the linear scores separated only the handful of densest patches from
// everything else. On log C, the split falls between the sparse, spatially random events
// (weak texture, shot noise) and structured responses, which is the split the paper asks for.
//
// Why the noise floor (step 4): most patches of a real view see no structure, only shot noise and
// weak texture, and their log C forms one dense population, the background; its densest point m
// is found by the half-sample mode, which a minority of structured patches does not move, and
// its width s from its lower side only, which structure (it only adds variance) does not reach.
// Otsu alone is a two-class rule: with three populations (background, moderate texture such as a
// checkered floor, a dense glyph poster) it splits wherever the weights put it, and on the office
// scene under shot noise that was between the floor and the poster, losing the floor (README).
// So tau is capped at noise_k background sigmas above m: a patch that far above the background
// is structured whatever else the image holds. It is bounded below by m: a patch at or below the
// typical background score is not an edge patch even when Otsu's split falls there (it did, on
// office without noise, when a few almost empty patches with scores decades lower pulled it down).
// When there is no tight background (no noise, widely spread weak texture) the cap lies above
// Otsu's split and the rule is Otsu.
//
// Why the pixel gate (step 5): R / sqrt(C(P)) measures a pixel against its own patch, so inside a
// patch just above the background a lone noise event scores as high as an edge does in a busy
// patch; with tau lowered to the noise cap such patches are edge patches (the cap also admits the
// upper tail of the background, which the max over t skews to the right), and their noise pixels
// were kept (precision 0.87 on office under noise, README). The gate asks of a pixel what the
// background cannot produce: a temporal difference above the strongest one that a typical quiet
// background patch holds (the median of their peaks). It is an empirical null, so it holds for
// sparse noise too, where one blurred event is many standard deviations of D above the patch mean
// and a k-sigma gate (tried: pixel_k * exp(m / 2)) let lone events through. Edges and dense
// texture fire several events per pixel and pass.
//
// Why step 5: the paper keeps "the maximum edge strength at each pixel" of the overlapping
// patches; with the patch score itself as that strength, M_raw is constant on the cells the patch
// grid cuts the image into, so M marked edge regions a patch wide (recall 0.2 on the simulator's
// ground truth, README). Patch coherence still decides where edges are (M_raw is zero outside
// edge patches); inside them, D_t(x) measured in units of the patch's own standard deviation
// sqrt(C(P)) says which pixels carry the temporal contrast, so a faint edge in a quiet patch
// weighs as much as a strong one in a busy patch. Where patches overlap, the largest ratio wins:
// the quietest edge patch covering the pixel sets its scale.
//
// Why it is invariant to a global scale s of E: B, D and R scale by s, C by s^2, so R / sqrt(C) and
// the log-domain thresholds (shifted by log s^2) are unchanged, the gate scales by s as R does,
// and the normalised maps do not change. M is therefore a property of the event pattern, not
// of the contrast threshold or window length.

#include "host/edges/image_ops.hpp"
#include "host/events/event_stream.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

// Both rules act on log C over the patches with C > 0 (step 4).
enum class PatchThresholdRule {
  Otsu,       // Otsu's split of log C: edge patches are the upper class
  MedianMad,  // median + mad_k * 1.4826 * MAD of log C (robust "k sigma above typical")
  OtsuNoiseFloor,  // min(max(Otsu, mode), mode + noise_k spread), the noise floor of log C
};

// Defaults are this engine's choices (the paper leaves them to its unavailable supplement). On the
// simulator study (README, "Edge maps") F1 moved by at most 0.01 for p = 8..24, rho = 0.5..0.75,
// sigma = 0.7..1, T = 4..8 and window lengths 5..20 ms; sigma = 1.5 lost 0.01..0.03 (it blurs fine
// texture away). The window length itself is the caller's (e2egs edges: --t0/--t1 over T windows;
// bench edge-quality: 10 ms). noise_k = 3 and pixel_k = 1 are the plain "3 sigmas above the
// background" and "above the background's own peak"; README lists F1 for 2..4 and 0.5..1.5.
struct EdgeMapParams {
  uint32_t windows = 4;        // T, consecutive event maps per edge map (>= 2)
  uint32_t patch_size = 16;    // p, pixels; must not exceed either image side
  double overlap = 0.5;        // rho in [0, 1): stride = max(1, round(p (1 - rho))) = 8 px
  double sigma = 1.0;          // G_sigma on each E_t, pixels; suppresses single-pixel noise events
  PatchThresholdRule rule = PatchThresholdRule::OtsuNoiseFloor;  // tau on log C
  double mad_k = 3.0;          // k of the MedianMad rule, in MADs of log C
  double noise_k = 3.0;        // k of the OtsuNoiseFloor cap, in background sigmas of log C
  double pixel_k = 1.0;        // pixel gate of step 5 in medians of the quiet background's peaks; 0: off
  double sigma_post = 1.0;     // smoothing of M_raw, pixels
  uint32_t closing_radius = 1; // r of the (2r+1)^2 square used for closing
};

// Stride of the patch grid for p and rho.
uint32_t patch_stride(uint32_t patch_size, double overlap);
// Patch origins along one axis of `extent` pixels: 0, stride, 2 stride, ... while the patch fits,
// plus extent - p when the last one stops short of the border. Requires 1 <= p <= extent.
std::vector<uint32_t> patch_origins(uint32_t extent, uint32_t patch_size, uint32_t stride);

// The background ("noise floor") population of log C and a threshold k of its sigmas above it:
// mode = half_sample_mode(log C), spread = 1.4826 * median(mode - log C over log C <= mode), the
// standard deviation of a normal population estimated from its lower half only; threshold =
// exp(mode + k * spread). Over the scores > 0; all zero when there is none.
struct NoiseFloor {
  double mode = 0.0;       // log C
  double spread = 0.0;     // log C
  double threshold = 0.0;  // C
};
NoiseFloor patch_noise_floor(std::span<const double> scores, double k);

// The pixel gate of step 5: pixel_k * the median of peaks[i] over the quiet background patches,
// those with 0 < scores[i] <= tau (not edge patches) and log scores[i] <= m, the half-sample mode
// of log C over the scores > 0 (the default rule has tau >= exp(m); under the others a mode above
// tau lies in the structured patches, not the background). 0 when there is no such patch or
// pixel_k = 0. Throws std::invalid_argument when the spans differ in length.
double pixel_gate(std::span<const double> scores, std::span<const double> peaks, const EdgeMapParams& params);

// tau of step 4 for these patch scores: exp of the rule applied to log C over the scores > 0.
// When the logs do not split (fewer than two distinct positive scores) Otsu gives the largest
// score, so that no patch exceeds it; with no positive score at all, tau = 0. OtsuNoiseFloor is
// min(max(that Otsu value, exp(mode)), patch_noise_floor(scores, noise_k).threshold).
double patch_threshold(std::span<const double> scores, const EdgeMapParams& params);

// All three decisions of steps 4-5 from one pass over log C (one mode, one Otsu split): equal to
// patch_threshold, patch_noise_floor(scores, noise_k) and pixel_gate, which each take it alone.
struct PatchThresholds {
  double tau = 0.0;
  NoiseFloor noise_floor;
  double pixel_gate = 0.0;
};
PatchThresholds patch_thresholds(std::span<const double> scores, std::span<const double> peaks,
                                 const EdgeMapParams& params);

struct EdgePatch {
  uint32_t x = 0;  // top-left pixel; the patch covers [x, x + p) x [y, y + p)
  uint32_t y = 0;
  double score = 0.0;  // C(P), in the units of E squared
  double peak = 0.0;   // max over the patch of R = max_t D_t, in the units of E
  bool edge = false;   // score > tau
};

// Post-processing of M_raw (step 6), with its intermediate products.
struct EdgePostprocess {
  ScalarMap smoothed;       // S = G_sigma_post * M_raw
  double threshold = 0.0;   // Otsu over the non-zero values of S; 0 when they do not split
  BinaryMask kept;          // S > threshold
  BinaryMask support;       // closing of `kept`
  ScalarMap map;            // M in [0, 1], zero off `support`
};

// M = S on `kept`; a pixel that closing added takes the largest S of the kept pixels in its
// (2r+1)^2 neighbourhood (it has one: it lies in the dilation), so gaps are bridged at the
// strength of their ends rather than by the low smoothed value in the gap. Then M /= max M. A
// zero M_raw gives a zero M.
EdgePostprocess postprocess_edge_map(const ScalarMap& raw, double sigma_post, uint32_t closing_radius);

struct EdgeMapResult {
  SensorSize size;
  uint32_t patch_size = 0;
  uint32_t stride = 0;
  uint32_t patch_columns = 0;
  uint32_t patch_rows = 0;
  std::vector<EdgePatch> patches;  // row-major over the patch grid: [row * patch_columns + column]
  double tau = 0.0;                // patch threshold (patch_threshold)
  NoiseFloor noise_floor;          // patch_noise_floor(scores, noise_k), whatever the rule
  double pixel_gate = 0.0;         // R(x) <= pixel_gate counts as 0 (pixel_gate)
  size_t edge_patches = 0;
  ScalarMap raw;                   // M_raw, normalised to max 1 (all zero without edge patches)
  EdgePostprocess post;            // smoothed, threshold, kept, support
  ScalarMap map;                   // M in [0, 1] (same as post.map)
};

// `maps` are E_1..E_T, each width * height row-major. Throws std::invalid_argument naming the
// problem for: a zero image size; a map count other than params.windows or below 2; a map of the
// wrong size; a non-finite value; every map all zero; p = 0 or p larger than either side;
// overlap outside [0, 1); negative or non-finite sigmas, mad_k, noise_k or pixel_k. Maps that
// are non-zero but all equal (no temporal change) are not an error: every score is 0, no patch is
// an edge patch and M is zero everywhere.
EdgeMapResult compute_edge_map(SensorSize size, std::span<const std::vector<float>> maps,
                               const EdgeMapParams& params = {});
// The same for maps stored back to back, [window][pixel] (the layout of EventMaps::maps).
EdgeMapResult compute_edge_map(SensorSize size, std::span<const float> maps_window_major,
                               const EdgeMapParams& params = {});

}  // namespace e2egs::host
