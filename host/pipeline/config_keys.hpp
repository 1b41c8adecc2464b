#pragma once
// The one list of configuration keys (internal to host/pipeline/): visit_config walks every key
// of a Config in section order, handing a visitor the key's name, a reference to its value, its
// range and its documentation. The reader, the writer and config_keys() are visitors, so they
// cannot disagree about a key.

#include "host/pipeline/config.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

namespace e2egs::host::pipeline::detail {

// A closed or half-open interval; hi = infinity for no upper bound.
struct Limits {
  double lo = -INFINITY, hi = INFINITY;
  bool lo_open = false, hi_open = false;
};
inline constexpr Limits kPositive{0, INFINITY, true, false};
inline constexpr Limits kUnit{0, 1};

struct IntLimits {
  int64_t lo = 0, hi = INT64_MAX;
};

template <typename E, size_t N>
using Choices = std::array<std::pair<const char*, E>, N>;

inline constexpr Choices<WindowMode, 2> kWindowModes{{{"time", WindowMode::Time}, {"count", WindowMode::Count}}};
inline constexpr Choices<InitMode, 2> kInitModes{{{"edge", InitMode::Edge}, {"random", InitMode::Random}}};
inline constexpr Choices<InitMotion, 2> kInitMotions{{{"identity", InitMotion::Identity}, {"sweep", InitMotion::Sweep}}};
inline constexpr Choices<LossLog, 2> kLossLogs{{{"linlog", LossLog::LinLog}, {"log", LossLog::Log}}};
inline constexpr Choices<PatchThresholdRule, 3> kRules{{{"otsu_noise_floor", PatchThresholdRule::OtsuNoiseFloor},
                                                        {"otsu", PatchThresholdRule::Otsu},
                                                        {"median_mad", PatchThresholdRule::MedianMad}}};

// C is Config or const Config. The visitor provides section(name, doc), real(key, value, Limits,
// doc), integer(key, value, IntLimits, doc), boolean(key, value, doc), choice(key, value,
// Choices, doc).
template <typename C, typename V>
void visit_config(C& c, V& v) {
  constexpr int64_t kIters = 10'000'000, kCount = 100'000'000;
  v.section("chunk", "how the event stream is cut into tracking steps");
  v.real("duration", c.chunk.duration, {0, 3600},
         "seconds of events per chunk, at most as many chunks as events; 0: chunks end at the ground-truth pose "
         "timestamps (IncEventGS), which needs ground truth");

  v.section("events", "the event maps");
  v.real("contrast_threshold", c.events.contrast_threshold, {0, 10, true},
         "C of the event maps E = C sum(p), in log-intensity units (Replica 0.1, TUM-VIE about 0.2)");

  v.section("window", "the event windows [t, t + dt] each training iteration compares with a pair of renders");
  v.choice("mode", c.window.mode, kWindowModes,
           "\"time\": dt drawn in [dt_min, dt_max]; \"count\": the window holds a number of events drawn in "
           "[events_min, events_max] (IncEventGS)");
  v.real("dt_min", c.window.dt_min, {0, 10, true}, "seconds, shortest window (mode \"time\")");
  v.real("dt_max", c.window.dt_max, {0, 10, true}, "seconds, longest window (mode \"time\"), >= dt_min");
  v.integer("events_min", c.window.events_min, {1, 1'000'000'000}, "fewest events in a window (mode \"count\")");
  v.integer("events_max", c.window.events_max, {1, 1'000'000'000},
            "most events in a window (mode \"count\"), >= events_min");
  v.integer("per_iteration", c.window.per_iteration, {1, 64}, "windows drawn per iteration, losses averaged");
  v.integer("mapping_events_max", c.window.mapping_events_max, {0, 1'000'000'000},
            "most events in a window (mode \"count\") of the stages that fit the Gaussians (initialisation, "
            "bundle adjustment, final): a longer window sees more parallax; 0: events_max; else >= events_min");

  v.section("init", "initialisation of the first poses and Gaussians (paper Sec. 3.3)");
  v.choice("mode", c.init.mode, kInitModes,
           "\"edge\": edge-guided (r_edge of the Gaussians on edges); \"random\": all in the cube of random_extent");
  v.integer("chunks", c.init.chunks, {1, 100000}, "first chunks optimised together at initialisation");
  v.integer("iterations", c.init.iterations, {0, kIters}, "iterations of the initial optimisation");
  v.integer("gaussians", c.init.gaussians, {1, kCount}, "N_total, Gaussians made at initialisation");
  v.real("r_edge", c.init.r_edge, kUnit, "fraction of N_total placed on edges (paper: 0.1-0.3 best)");
  v.real("depth_min", c.init.depth_min, {0, 1e6, true}, "d_min of inverse-depth sampling, scene units");
  v.real("depth_max", c.init.depth_max, {0, 1e6, true}, "d_max of inverse-depth sampling, > depth_min");
  v.real("random_extent", c.init.random_extent, {0, 1e6, true},
         "mode \"random\": Gaussians uniform in the cube [-e, e]^3 (IncEventGS: 3)");
  v.real("f_dc_spread", c.init.f_dc_spread, {0, 10}, "edge Gaussians' initial f_dc uniform in edge_init.f_dc +- this (edge contrast to start from)");
  v.boolean("constant_velocity", c.init.constant_velocity,
            "the initial knots share one constant velocity T_k = Exp(s_k xi) T_0 (s_k = (t_k - t_0) / (t_1 - t_0)) "
            "during the initialisation; false: one free pose per knot (IncEventGS). Measured worse on tiny_room "
            "(README, \"Reconstruction\")");
  v.boolean("growing", c.init.growing,
            "the initialisation fits chunk 1, then 1-2, ... (iterations split evenly), each new knot seeded by "
            "constant velocity; false: all initial chunks at once, every knot from the identity (IncEventGS)");
  v.boolean("groundtruth_poses", c.init.groundtruth_poses,
            "diagnostic oracle: the initial knots from the ground truth, relative to the first (not pose-free)");
  v.choice("motion", c.init.motion, kInitMotions,
           "the initial knots: \"identity\" (IncEventGS), or \"sweep\": at the constant velocity under which the "
           "initial chunks' event rays meet best in a space sweep of the first view");
  v.integer("motion_evaluations", c.init.motion_evaluations, {1, 1000000},
            "sweeps the \"sweep\" motion search may evaluate");
  v.boolean("event_depth", c.init.event_depth,
            "the Gaussians slide along their rays of the first view to the depth a space sweep of the initial chunks' "
            "events gives at the initial knots (EMVS): before the initialisation when the knots come from the motion "
            "sweep or the oracle, after it (and it runs again) from identity knots");
  v.integer("event_depth_planes", c.init.event_depth_planes, {2, 4096},
            "depth planes of the sweep, uniform in inverse depth over [depth_min, depth_max]");
  v.integer("event_depth_iterations", c.init.event_depth_iterations, {0, kIters},
            "initialisation iterations after the Gaussians are moved to the swept depth (identity knots only)");
  v.boolean("groundtruth_depth", c.init.groundtruth_depth,
            "diagnostic oracle: each initial Gaussian slides along its ray of the first view to the ground-truth "
            "depth there (a depth.txt frame list beside the events, as `e2egs simulate` writes; not depth-free)");

  v.section("edges", "the temporal-coherence edge map (paper Sec. 3.2; host/edges/edge_map.hpp)");
  v.real("duration", c.edges.duration, {0, 3600},
         "seconds of events split into the edge map's event maps; 0: the first chunk");
  v.integer("windows", c.edges.windows, {2, 64}, "T, consecutive event maps");
  v.integer("patch_size", c.edges.patch_size, {1, 4096}, "p, patch side in pixels");
  v.real("overlap", c.edges.overlap, {0, 1, false, true}, "rho, patch overlap; stride max(1, round(p (1 - rho)))");
  v.real("sigma", c.edges.sigma, {0, 100}, "G_sigma on each event map, pixels");
  v.choice("rule", c.edges.rule, kRules,
           "patch threshold tau on log C: Otsu's split clamped to [m, m + noise_k s] of the noise floor (mode m, "
           "lower-side sigma s), Otsu's split alone, or median + mad_k * 1.4826 * MAD");
  v.real("mad_k", c.edges.mad_k, {0, 100}, "k of rule \"median_mad\"");
  v.real("noise_k", c.edges.noise_k, {0, 100}, "k of rule \"otsu_noise_floor\", sigmas of the noise floor of log C");
  v.real("pixel_k", c.edges.pixel_k, {0, 100},
         "pixel gate: max_t D_t counts only above pixel_k * the median peak (max_t D_t) of the quiet background "
         "patches (log C <= noise-floor mode); 0: off");
  v.real("sigma_post", c.edges.sigma_post, {0, 100}, "smoothing of M_raw, pixels");
  v.integer("closing_radius", c.edges.closing_radius, {0, 64}, "morphological closing radius, pixels");

  v.section("edge_init", "edge-guided Gaussians (paper Sec. 3.3; host/edges/edge_init.hpp)");
  v.real("edge_threshold", c.edge_init.edge_threshold, {0, 1, false, true}, "a pixel is an edge point when M > this");
  v.integer("knn", c.edge_init.knn, {1, 256}, "k nearest neighbours of the PCA normals");
  v.integer("tile", c.edge_init.tile, {1, 4096}, "s, quadtree top-level tile side, pixels");
  v.real("angle_threshold", c.edge_init.angle_threshold, {0, 180, true},
         "theta, degrees: a tile splits while its normals' circular std is >= theta");
  v.integer("max_depth", c.edge_init.max_depth, {0, 12}, "D, deepest quadtree level");
  v.real("opacity", c.edge_init.opacity, {0, 1, true, true}, "initial opacity of every Gaussian");
  v.real("f_dc", c.edge_init.f_dc, {-10, 10}, "initial DC coefficient (0: grey 0.5)");

  v.section("loss", "the training loss (paper Sec. 3.4)");
  v.boolean("edge", c.loss.edge,
            "the edge loss: weight the event loss by 1 + beta M; false: beta = 0 (formerly loss.edge_weighted, "
            "still read)");
  v.real("beta", c.loss.beta, {0, 1000}, "beta of the edge weight 1 + beta M(x)");
  v.real("lambda", c.loss.lambda, kUnit, "lambda: L = (1 - lambda) L_edge + lambda (1 - SSIM)");
  v.choice("log", c.loss.log, kLossLogs,
           "L of the synthesised map: \"linlog\" (x ln(20)/20 below 20 on 0..255, ln x above) or \"log\"");
  v.integer("border", c.loss.border, {0, 1000}, "pixels masked at the image border (IncEventGS: 20)");
  v.real("alpha_threshold", c.loss.alpha_threshold, kUnit, "pixels whose rendered alpha is <= this are masked");
  v.real("blur_share", c.loss.blur_share, kUnit,
         "gamma: L_edge = (1 - gamma) w (E_hat - E)^2 + gamma kappa w (G*E_hat - G*E)^2, G SSIM's window "
         "(sigma 1.5 px), kappa = 1 / sum(taps^2); 0: the paper's L2");

  v.section("tracking", "per-chunk pose tracking of the newest knot");
  v.integer("iterations", c.tracking.iterations, {0, kIters}, "iterations per chunk (IncEventGS: 201)");
  v.real("lr_pose", c.tracking.lr_pose, {0, 10, true}, "Adam learning rate of the tracked pose");
  v.boolean("constant_velocity", c.tracking.constant_velocity,
            "seed the new knot by constant velocity; false: a copy of the previous knot");
  v.real("prior_weight", c.tracking.prior_weight, {0, 1e12},
         "weight w of the constant-velocity prior on the tracked knot, 1/2 w sum_i (xi_i / sigma_i)^2 over "
         "xi = Log(T T_cv^-1) in the camera frame, in loss units; 0: off (IncEventGS)");
  v.real("prior_sigma_translation", c.tracking.prior_sigma_translation, kPositive,
         "sigma of the prior's translation axes, scene units");
  v.real("prior_sigma_rotation", c.tracking.prior_sigma_rotation, kPositive,
         "sigma of the prior's rotation axes, degrees");
  v.boolean("groundtruth_oracle", c.tracking.groundtruth_oracle,
            "diagnostic oracle: the map is built at the true poses (initial knots from the ground truth, no stage "
            "but tracking moves a knot); each tracked knot's error against the truth goes to metrics.json "
            "(tracking_oracle.online), then the knot is put at the truth");
  v.boolean("retrack_final", c.tracking.retrack_final,
            "diagnostic: after the final bundle adjustment every chunk is tracked again on the final map from the "
            "ground truth's knots, its error to metrics.json (tracking_oracle.retrack); the written trajectory "
            "stays the run's");
  v.integer("window_chunks", c.tracking.window_chunks, {1, 100000},
            "a tracking window may start this many chunks back (1: inside the new chunk); every window ends in the "
            "new chunk, the older knots held");
  v.integer("events_max", c.tracking.events_max, {0, 1'000'000'000},
            "most events in a tracking window (mode \"count\"); 0: window.events_max; else >= window.events_min");
  v.real("prior_flow_stiffness", c.tracking.prior_flow_stiffness, {0, 1e6},
         "the constant-velocity prior's stiffness along the two knot motions that move the image centre times this "
         "(as mapping.smoothing_flow_stiffness); 1: the same in every direction");
  v.boolean("oracle_free_final", c.tracking.oracle_free_final,
            "diagnostic, with groundtruth_oracle: the final bundle adjustment moves the knots from the truth's (under "
            "the smoothness prior as configured), so that metrics.json tells how far the loss and the prior pull a "
            "path that starts at the truth on a map built at it");
  v.real("prior_heading_stiffness", c.tracking.prior_heading_stiffness, {0, 1e6},
         "the constant-velocity prior's translation stiffness across the seed's step (the heading) times this, the "
         "speed's (along it) kept; 1: the same in every direction");
  v.real("prior_rotation_stiffness", c.tracking.prior_rotation_stiffness, {0, 1e6},
         "the constant-velocity prior's rotation stiffness times this; 1: as the sigmas give it");
  v.real("prior_roll_stiffness", c.tracking.prior_roll_stiffness, {0, 1e6},
         "the constant-velocity prior's stiffness on the roll (the rotation about the optical axis) times this, on "
         "top of prior_rotation_stiffness; 1: as the rest of the rotation");
  v.real("seed_roll_decay", c.tracking.seed_roll_decay, {0, 1},
         "tracking's constant-velocity seed, and so the prior's mean, with the last knot interval's roll rate (about "
         "the optical axis) times 1 - this; 0: constant velocity in every axis");
  v.real("seed_rotation_trend", c.tracking.seed_rotation_trend, {0, 10},
         "tracking's seed, and so the prior's mean, with the rotation rate's change over the last "
         "seed_rotation_trend_chunks knot intervals (per interval) times this carried on, the translation at "
         "constant velocity; 0: constant velocity, 1: a constant angular acceleration");
  v.integer("seed_rotation_trend_chunks", c.tracking.seed_rotation_trend_chunks, {1, 1000},
            "knot intervals over which seed_rotation_trend measures the rotation rate's change");

  v.section("mapping", "bundle adjustment of poses and Gaussians");
  v.integer("window_chunks", c.mapping.window_chunks, {1, 100000}, "chunks in the local window (IncEventGS: 20-25)");
  v.integer("every", c.mapping.every, {1, 100000}, "a local bundle adjustment every this many chunks");
  v.integer("iterations", c.mapping.iterations, {0, kIters}, "iterations of a local bundle adjustment");
  v.integer("global_every", c.mapping.global_every, {0, 100000},
            "a global bundle adjustment every this many chunks; 0: none until the final one");
  v.integer("global_iterations", c.mapping.global_iterations, {0, kIters}, "iterations of a global one");
  v.integer("final_iterations", c.mapping.final_iterations, {0, kIters}, "iterations of the final global one");
  v.integer("new_gaussians", c.mapping.new_gaussians, {0, kCount},
            "at most this many Gaussians added per bundle adjustment, at poorly covered pixels");
  v.real("new_alpha_threshold", c.mapping.new_alpha_threshold, kUnit,
         "pixels whose rendered alpha is below this get new Gaussians");
  v.integer("event_depth_chunks", c.mapping.event_depth_chunks, {0, 100000},
            "before each local bundle adjustment the Gaussians slide along their rays of the middle view of the last "
            "this many chunks to the depth a space sweep of their events gives at the current knots (EMVS, "
            "init.event_depth_planes planes over [init.depth_min, init.depth_max]); 0 (or mapping.iterations = 0): off");
  v.integer("event_depth_fill", c.mapping.event_depth_fill, {0, 64},
            "a Gaussian within this many pixels (a box) of the swept depths of event_depth_chunks takes their median; "
            "0: only one on such a pixel moves");
  v.real("smoothing_weight", c.mapping.smoothing_weight, {0, 1e12},
         "weight of a prior pulling each knot the initialisation or a bundle adjustment moves (lr.pose > 0) towards the "
         "geodesic between its neighbours, with tracking.prior_sigma_translation / prior_sigma_rotation; 0: off (IncEventGS)");
  v.integer("new_depth_radius", c.mapping.new_depth_radius, {0, 4096},
            "a new Gaussian starts at the median rendered depth of the covered pixels (alpha > 0.5) within this many "
            "pixels (a box) of its own, widened to the nearest covered ones when there are none; 0: the whole view's "
            "median");
  v.integer("max_gaussians", c.mapping.max_gaussians, {0, kCount},
            "the bundle adjustments' new Gaussians may fill the model up to this many, densification only up to "
            "densify.max_gaussians; 0: densify.max_gaussians for both; else >= densify.max_gaussians");
  v.real("smoothing_flow_stiffness", c.mapping.smoothing_flow_stiffness, {0, 1e6},
         "the smoothness prior's stiffness along the two knot motions that move the image centre (rho_x / d + "
         "theta_y, rho_y / d - theta_x at the scene's median depth d) times this; the parallax combinations and the "
         "other axes keep theirs; 1: the same in every direction, 0: those flows free");
  v.real("smoothing_cross_stiffness", c.mapping.smoothing_cross_stiffness, {0, 1e6},
         "the smoothness prior's translation stiffness across the knot's direction of travel (its neighbours' step "
         "in the camera frame) times this, so that below 1 it holds the speed more than the heading; 1: the same in "
         "every direction");
  v.real("final_smoothing_scale", c.mapping.final_smoothing_scale, {0, 1e6},
         "the final bundle adjustment's smoothness prior weight is smoothing_weight times this; 1: as in the local "
         "ones, 0: off there");
  v.integer("smoothing_heading_reach", c.mapping.smoothing_heading_reach, {1, 2},
            "knots either side that set the smoothness prior's mean for the translation across the direction of "
            "travel: 1 the geodesic between the neighbours (zero at constant velocity), 2 the cubic in time through "
            "two either side (zero at constant acceleration; a quadratic at the path's ends)");
  v.integer("smoothing_speed_reach", c.mapping.smoothing_speed_reach, {1, 2},
            "the same for the translation along the direction of travel (the speed)");
  v.integer("smoothing_rotation_reach", c.mapping.smoothing_rotation_reach, {1, 2}, "the same for the rotation");
  v.real("smoothing_roll_stiffness", c.mapping.smoothing_roll_stiffness, {0, 1e6},
         "the smoothness prior's stiffness on the roll (the rotation about the optical axis, which no translation "
         "mimics at the image centre) times this; 1: as the rest of the rotation");
  v.integer("smoothing_roll_reach", c.mapping.smoothing_roll_reach, {0, 2},
            "smoothing_rotation_reach for the roll alone; 0: smoothing_rotation_reach");
  v.integer("held_knots", c.mapping.held_knots, {0, 1000},
            "knots at the start of the local bundle adjustment's window that it holds where tracking and the "
            "earlier adjustments put them (the window's scale tied to the path before it); 0: all of them move");
  v.real("roll_sweep_degrees", c.mapping.roll_sweep_degrees, {0, 3600},
         "before each local bundle adjustment its window's knots are rolled about their optical axes by rate x (t - "
         "the window's first knot time), the rate within this many degrees per second either side chosen so that "
         "the window's events focus best in a space sweep (32 planes over [init.depth_min, init.depth_max]); 0: off");
  v.integer("roll_sweep_evaluations", c.mapping.roll_sweep_evaluations, {3, 1000},
            "focus evaluations of each roll sweep (a golden-section search; the current knots' included)");
  v.boolean("hold_initial_knots", c.mapping.hold_initial_knots,
            "the local, global and final bundle adjustments hold the initial knots (1 to init.chunks) where the "
            "initialisation put them, so that none rescales the path from its start; false: they move");

  v.section("lr", "Adam learning rates of bundle adjustment");
  v.real("means", c.lr.means, {0, 10, true}, "means, times the scene scale");
  v.real("log_scales", c.lr.log_scales, {0, 10, true}, "log scales");
  v.real("rotation", c.lr.rotation, {0, 10, true}, "quaternions");
  v.real("opacity", c.lr.opacity, {0, 10, true}, "opacity logits");
  v.real("f_dc", c.lr.f_dc, {0, 10, true}, "DC colour coefficients");
  v.real("pose", c.lr.pose, {0, 10},
         "pose knots in the initialisation and bundle adjustment (0: they keep the poses the motion sweep and "
         "tracking give)");
  v.real("pose_translation_depth", c.lr.pose_translation_depth, {0, 1e6},
         "> 0: every stage's knot translation steps (tracking's included) are the rotation steps' times this times the "
         "scene scale (the Gaussians' median depth), so that at 1 both move a point at that depth about as far in the "
         "image; 0: the same number in scene units (IncEventGS)");
  v.real("pose_epsilon", c.lr.pose_epsilon, {0, 1e6, true},
         "Adam epsilon of the knots in the initialisation and bundle adjustment (tracking keeps 1e-8): near the "
         "gradients' size (~1 on the tiny room) a component whose gradient is smaller steps in proportion to it, "
         "where Adam's steps are about lr.pose whatever the pull");
  v.real("opacity_decay", c.lr.opacity_decay, {0, 1e6},
         "L1 pull of the opacities towards 0 wherever the Gaussians are stepped (the gradient of this times the sum "
         "of the opacities, added to each opacity logit's): Gaussians the event loss does not hold fade and are "
         "pruned; 0: off");
  v.real("init_pose_scale", c.lr.init_pose_scale, {0, 1e6},
         "the initialisation's knot rate is lr.pose times this (0: the knots keep the motion sweep's poses through "
         "it); bundle adjustment keeps lr.pose");

  v.section("densify", "densification and pruning (3DGS rules)");
  v.integer("every", c.densify.every, {0, kIters}, "densify and prune every this many iterations of a bundle "
            "adjustment; 0: never");
  v.integer("until", c.densify.until, {0, kIters}, "only while a bundle adjustment's iteration is below this");
  v.real("grad_threshold", c.densify.grad_threshold, {0, 1, true}, "mean 2D mean-gradient norm that triggers growth");
  v.real("percent_dense", c.densify.percent_dense, {0, 1, true},
         "clone below, split above this fraction of the scene scale");
  v.real("prune_scale", c.densify.prune_scale, {0, 100, true},
         "prune Gaussians larger than this fraction of the scene scale");
  v.real("min_opacity", c.densify.min_opacity, {0, 1, false, true}, "prune Gaussians below this opacity");
  v.integer("opacity_reset_every", c.densify.opacity_reset_every, {0, kIters},
            "reset opacities every this many mapping iterations (counted over the run); 0: never");
  v.integer("max_gaussians", c.densify.max_gaussians, {1, kCount}, "no growth beyond this many, >= init.gaussians");

  v.section("render", "rendering");
  v.real("background", c.render.background, kUnit, "background intensity in [0, 1]");
  v.integer("tile_size", c.render.tile_size, {0, 16},
            "edge of the rasterisers' screen tiles in pixels, 8 or 16 (images alike, gradients to rounding); "
            "0: by device, 8 on CPU devices, 16 elsewhere");

  v.section("run", "the run itself");
  v.integer("seed", c.run.seed, {}, "seed of every random draw (windows, initialisation)");
  v.integer("dump_every", c.run.dump_every, {0, 1'000'000},
            "write inspection images (render, measured and synthesised event maps, edge map, weighted error) "
            "to dumps/ every this many iterations; 0: none");
  v.integer("inject_nan_at", c.run.inject_nan_at, {},
            "diagnostic fault: before the run's iteration N (counted over every stage from 1) the stage's last "
            "knot becomes NaN, as a diverging optimisation would leave it, to exercise the divergence handling "
            "(the stage's state before it kept, exit 3); 0: off");
  v.real("divergence_factor", c.run.divergence_factor, {0, 1e12},
         "a finite loss above this many times the median of the run's last 100 losses (those of iterations that "
         "compared pixels, once there are 10) is an exploding optimisation: the stage's state before it is kept "
         "and the run stops (exit 3); 0: only a non-finite loss stops it; else > 1");
  v.integer("inject_explosion_at", c.run.inject_explosion_at, {},
            "diagnostic fault: before the run's iteration N (counted over every stage from 1) the Gaussians' "
            "intensities blow up (alternately about 1e29 and 0), as exploding colours would leave them, to exercise "
            "the exploding-loss handling; 0: off");
}

}  // namespace e2egs::host::pipeline::detail
