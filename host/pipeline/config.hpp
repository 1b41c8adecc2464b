#pragma once
// The reconstruction configuration: every hyperparameter of the pipeline, in TOML sections
// (docs/config.md documents each key, its default and its range; config_keys() lists them).
//
// Defaults are the Replica-scale values of the IncEventGS pipeline the paper adopts
// (/work/shared/reference/FACTS.md section 2) where that pipeline fixes them, and this engine's
// documented choices where the paper leaves them open. Presets (`tiny`, `replica`, `tum-vie`)
// are TOML texts applied on top of the defaults; a config file may name one with a top-level
// `preset = "..."` and override keys after it. `--set section.key=value` overrides apply last.
// Unknown keys, wrong types and out-of-range values are errors naming the key (and file:line).

#include "host/edges/edge_init.hpp"
#include "host/edges/edge_map.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace e2egs::host::pipeline {

enum class WindowMode { Time, Count };
enum class InitMode { Edge, Random };
enum class InitMotion { Identity, Sweep };
enum class LossLog { LinLog, Log };

struct ChunkConfig {
  double duration = 0.0;  // seconds; 0: chunks end at the ground-truth pose timestamps
  bool operator==(const ChunkConfig&) const = default;
};

struct EventsConfig {
  double contrast_threshold = 0.1;  // C of the event maps E = C sum(p) (Replica 0.1, TUM-VIE ~0.2)
  bool operator==(const EventsConfig&) const = default;
};

struct WindowConfig {
  WindowMode mode = WindowMode::Count;
  double dt_min = 0.005, dt_max = 0.02;           // seconds, mode "time"
  uint32_t events_min = 80000, events_max = 400000;  // mode "count"
  uint32_t per_iteration = 5;
  uint32_t mapping_events_max = 0;  // mode "count", stages that fit the Gaussians; 0: events_max
  bool operator==(const WindowConfig&) const = default;
};

struct InitConfig {
  InitMode mode = InitMode::Edge;
  uint32_t chunks = 4;         // first chunks whose poses and Gaussians are initialised together
  uint32_t iterations = 4501;
  uint32_t gaussians = 100000;  // N_total
  double r_edge = 0.3;
  double depth_min = 0.5, depth_max = 6.0;  // inverse-depth sampling range, scene units
  double random_extent = 3.0;               // random init: half-size of the cube [-e, e]^3
  double f_dc_spread = 0.0;  // edge Gaussians: f_dc uniform in edge_init.f_dc +- this (0: all the same grey)
  // The initial knots move together at one constant velocity (6 unknowns instead of 6 per knot)
  // while the scene is still being formed; false: each knot on its own (IncEventGS).
  bool constant_velocity = false;
  // The initialisation grows one chunk at a time: its iterations split evenly over init.chunks
  // phases, phase j fitting chunks 1..j with knot j seeded by constant velocity from the knots
  // before it; false: every initial knot starts at the identity and all chunks are fitted at once.
  bool growing = false;
  bool groundtruth_poses = false;  // diagnostic oracle: initial knots from the ground truth (not pose-free)
  // The initial knots: all at the identity (IncEventGS), or at the constant velocity whose rays
  // meet best in a space sweep of the initial chunks (host/pipeline/sweep_motion.hpp).
  InitMotion motion = InitMotion::Identity;
  uint32_t motion_evaluations = 600;
  // Depth from events (space sweep, host/pipeline/event_depth.hpp): the Gaussians slide along
  // their rays of the first view to the depth the initial knots and the initial chunks' events
  // give. With knots from the sweep or the oracle before the initialisation; from identity knots
  // after it, and the initialisation then runs again for event_depth_iterations.
  bool event_depth = false;
  uint32_t event_depth_planes = 64;
  uint32_t event_depth_iterations = 150;
  bool groundtruth_depth = false;  // diagnostic oracle: initial Gaussians at the ground-truth depth of the first view
  bool operator==(const InitConfig&) const = default;
};

// Mirrors EdgeMapParams (host/edges/edge_map.hpp), plus the span of events the maps cover.
struct EdgesConfig {
  double duration = 0.0;  // seconds of events split into `windows` maps; 0: the first init chunk
  uint32_t windows = 4;
  uint32_t patch_size = 16;
  double overlap = 0.5;
  double sigma = 1.0;
  PatchThresholdRule rule = PatchThresholdRule::OtsuNoiseFloor;
  double mad_k = 3.0;
  double noise_k = 3.0;
  double pixel_k = 1.0;
  double sigma_post = 1.0;
  uint32_t closing_radius = 1;
  bool operator==(const EdgesConfig&) const = default;
};

// Mirrors EdgeInitParams / QuadtreeParams; N_total, r_edge, depths and seed live in [init]/[run].
struct EdgeInitConfig {
  double edge_threshold = 0.5;
  uint32_t knn = 8;
  uint32_t tile = 32;
  double angle_threshold = 10.0;  // degrees
  uint32_t max_depth = 3;
  double opacity = 0.1;
  double f_dc = 0.0;
  bool operator==(const EdgeInitConfig&) const = default;
};

struct LossConfig {
  bool edge = true;  // the paper's edge loss, weight 1 + beta M; false: beta = 0, the plain event loss
  double beta = 1.0;
  double lambda = 0.1;
  LossLog log = LossLog::LinLog;
  uint32_t border = 20;          // pixels masked at the image border
  double alpha_threshold = 0.8;  // pixels with rendered alpha <= this are masked
  double blur_share = 0.0;       // gamma: share of L_edge on the maps blurred by SSIM's window
  bool operator==(const LossConfig&) const = default;
};

struct TrackingConfig {
  uint32_t iterations = 201;
  double lr_pose = 1e-4;
  bool constant_velocity = true;
  // Constant-velocity prior on the tracked knot: weight / sigma^2 per axis of Log(T T_cv^-1) in the
  // camera frame, in loss units (0: off, as in IncEventGS).
  double prior_weight = 0.0;
  double prior_sigma_translation = 0.01;  // scene units
  double prior_sigma_rotation = 0.2;      // degrees
  // Diagnostics that need the ground truth (not pose-free). groundtruth_oracle: the initial knots
  // are the truth's, each tracked knot is compared with the truth and then put at it, and no other
  // stage moves a knot, so that the map is built at the true poses. retrack_final: after the final bundle
  // adjustment every chunk is tracked once more on the final map, from the truth's knots.
  bool groundtruth_oracle = false;
  bool retrack_final = false;
  // Tracking's windows may start this many chunks back (1: within the new chunk); every window
  // ends in the new chunk, so each one constrains its knot, and a longer one sees more parallax.
  uint32_t window_chunks = 1;
  uint32_t events_max = 0;  // mode "count": most events in a tracking window; 0: window.events_max
  double prior_flow_stiffness = 1.0;  // as mapping.smoothing_flow_stiffness, for the constant-velocity prior
  // Diagnostic, with groundtruth_oracle: the final bundle adjustment moves the knots (from the
  // truth's, under the smoothness prior as configured), to measure how far the loss and the prior
  // pull a path that starts at the truth on a map built at it.
  bool oracle_free_final = false;
  // The constant-velocity prior's stiffness across the seed's step (the heading) and on the
  // rotation times these, the speed's (along it) kept; 1: the same everywhere (motion_priors.hpp).
  double prior_heading_stiffness = 1.0;
  double prior_rotation_stiffness = 1.0;
  // ... and on the roll (the rotation about the optical axis) times this besides (motion_priors.hpp).
  double prior_roll_stiffness = 1.0;
  // The constant-velocity seed (and the prior's mean) with the last knot interval's roll rate times
  // 1 - seed_roll_decay (motion_priors.hpp roll_decayed_step); 0: constant velocity in every axis.
  double seed_roll_decay = 0.0;
  // ... and with the rotation rate's change over the last seed_rotation_trend_chunks knot intervals,
  // per interval, times seed_rotation_trend carried on (motion_priors.hpp rotation_trend_step), the
  // translation at constant velocity; 0: constant velocity.
  double seed_rotation_trend = 0.0;
  uint32_t seed_rotation_trend_chunks = 6;
  bool operator==(const TrackingConfig&) const = default;
};

struct MappingConfig {
  uint32_t window_chunks = 20;
  uint32_t every = 1;
  uint32_t iterations = 1501;
  uint32_t global_every = 20;
  uint32_t global_iterations = 2500;
  uint32_t final_iterations = 4500;
  uint32_t new_gaussians = 1000;
  double new_alpha_threshold = 0.8;
  // Before each local bundle adjustment the Gaussians slide along their rays of the middle view of
  // the last event_depth_chunks chunks to the depth a space sweep of those chunks' events gives at
  // the current knots (EMVS over a longer baseline than the bundle adjustment's window sees); 0: off.
  uint32_t event_depth_chunks = 0;
  // ... and Gaussians within this many pixels of a swept depth take it (the median of those in
  // the box; 0: only those on such a pixel).
  uint32_t event_depth_fill = 0;
  // Weight of the smoothness prior on the knots the initialisation and bundle adjustment move
  // (host/pipeline/motion_priors.hpp), with tracking's prior sigmas; 0: off (IncEventGS).
  double smoothing_weight = 0.0;
  // New Gaussians at the median rendered depth of the covered pixels within this many pixels of
  // theirs (0: of the whole view). Structure entering at the image border is rarely at the depth
  // of the view's middle, and a wrong depth there becomes a wrong translation scale later.
  uint32_t new_depth_radius = 0;
  // Room for the new Gaussians beyond what densification may grow to (densify.max_gaussians);
  // 0: none beyond it.
  uint32_t max_gaussians = 0;
  // The smoothness prior's stiffness along the knot motions that move the image centre (at the
  // scene's median depth) times this; 1: the same in every direction (motion_priors.hpp).
  double smoothing_flow_stiffness = 1.0;
  // The smoothness prior's translation stiffness across the direction of travel times this; 1:
  // the same in every direction (motion_priors.hpp).
  double smoothing_cross_stiffness = 1.0;
  // The final bundle adjustment's smoothness weight is smoothing_weight times this: its windows
  // span the whole path, so the events may hold a shape the local windows could not.
  double final_smoothing_scale = 1.0;
  // Knots either side that set the smoothness prior's mean, for the translation across the
  // direction of travel (heading), along it (speed) and the rotation: 1 the neighbours' geodesic
  // (constant velocity), 2 the cubic through two either side (motion_priors.hpp).
  uint32_t smoothing_heading_reach = 1;
  uint32_t smoothing_speed_reach = 1;
  uint32_t smoothing_rotation_reach = 1;
  // The smoothness prior on the roll (the rotation about the optical axis): its stiffness times this,
  // and its reach (0: the rotation's).
  double smoothing_roll_stiffness = 1.0;
  uint32_t smoothing_roll_reach = 0;
  // The local bundle adjustment holds its window's first held_knots knots where tracking and the
  // earlier adjustments put them, so that the window's motion (its scale above all) is tied to the
  // path before it rather than free with the map; 0: every knot of the window moves.
  uint32_t held_knots = 0;
  // Before each local bundle adjustment its window's knots are rolled about their optical axes at
  // the rate, within this many degrees per second either side, under which the window's events
  // focus best in a space sweep (host/pipeline/roll_sweep.hpp); 0: off.
  double roll_sweep_degrees = 0.0;
  uint32_t roll_sweep_evaluations = 16;
  // The bundle adjustments hold the initial knots where the initialisation put them (with the tiny
  // preset, at the motion sweep's velocity), so that none rescales the path from its start.
  bool hold_initial_knots = false;
  bool operator==(const MappingConfig&) const = default;
};

struct LearningRates {
  double means = 1.6e-4;  // times the scene scale
  double log_scales = 5e-3;
  double rotation = 1e-3;
  double opacity = 5e-2;
  double f_dc = 2.5e-3;
  double pose = 1e-4;  // knots refined by bundle adjustment
  // > 0: the knots' translation steps (tracking's too) are the rotation's times this times the
  // scene scale; 0: the same number in scene units (IncEventGS).
  double pose_translation_depth = 0.0;
  // Adam epsilon of the knots where lr.pose applies (initialisation, bundle adjustment); tracking
  // keeps Adam's 1e-8.
  double pose_epsilon = 1e-8;
  // An L1 pull of the Gaussians' opacities towards 0 wherever Adam steps them (the gradient of
  // opacity_decay x sum of the opacities); 0: off.
  double opacity_decay = 0.0;
  // The initialisation's knot rate is lr.pose times this (0: the knots keep the motion sweep's
  // poses through it); bundle adjustment keeps lr.pose.
  double init_pose_scale = 1.0;
  bool operator==(const LearningRates&) const = default;
};

struct DensifyConfig {
  uint32_t every = 100;
  uint32_t until = 1000;
  double grad_threshold = 2e-4;
  double percent_dense = 0.01;
  double prune_scale = 0.1;
  double min_opacity = 0.1;
  uint32_t opacity_reset_every = 3000;
  uint32_t max_gaussians = 1000000;
  bool operator==(const DensifyConfig&) const = default;
};

struct RenderConfig {
  double background = 0.0;
  uint32_t tile_size = 0;  // the rasterisers' screen tiles (host/gpu/splat_renderer.hpp); 0: by device
  bool operator==(const RenderConfig&) const = default;
};

struct RunConfig {
  uint64_t seed = 1;
  uint32_t dump_every = 0;
  uint64_t inject_nan_at = 0;  // a diagnostic fault: see config_keys.hpp
  double divergence_factor = 100.0;
  uint64_t inject_explosion_at = 0;  // a diagnostic fault: see config_keys.hpp
  bool operator==(const RunConfig&) const = default;
};

struct Config {
  ChunkConfig chunk;
  EventsConfig events;
  WindowConfig window;
  InitConfig init;
  EdgesConfig edges;
  EdgeInitConfig edge_init;
  LossConfig loss;
  TrackingConfig tracking;
  MappingConfig mapping;
  LearningRates lr;
  DensifyConfig densify;
  RenderConfig render;
  RunConfig run;
  bool operator==(const Config&) const = default;
};

using Overrides = std::vector<std::pair<std::string, std::string>>;  // ("section.key", TOML value)

// "key=value" arguments of --set split at the first '='; InputError for one without '='.
Overrides parse_set_arguments(const std::vector<std::string>& sets);

std::vector<std::string> preset_names();  // tiny, replica, tum-vie
// The defaults with a preset applied, then the overrides. InputError for an unknown name.
Config preset_config(std::string_view name, const Overrides& overrides = {});
// TOML text on top of the defaults (or of the preset it names), then the overrides; errors name
// `source_name`:line and the key, or the --set argument.
Config parse_config(std::string_view toml_text, const std::string& source_name, const Overrides& overrides = {});
Config load_config(const std::filesystem::path& path, const Overrides& overrides = {});

// Every key with its value, one section after another, each key under a comment line that says
// what it is; parse_config of the text gives the same Config back.
std::string config_to_toml(const Config& config);
void write_config(const std::filesystem::path& path, const Config& config);

// The parameter structs of the modules the config mirrors. edge_init_params is for init.mode
// "edge" (init.mode "random" places Gaussians in the cube of init.random_extent instead).
EdgeMapParams edge_map_params(const Config& config);
EdgeInitParams edge_init_params(const Config& config);

// InputError naming the key when a value does not fit the data's sensor (an edge patch larger
// than the image), so that a run stops before it starts rather than in its first edge map.
void check_fits_sensor(const Config& config, uint32_t width, uint32_t height);

struct ConfigKey {
  std::string name;     // "section.key"
  std::string type;     // "number", "integer", "boolean", or the choices "a|b"
  std::string range;    // e.g. "[0, 1]", "> 0"; empty for booleans and choices
  std::string fallback; // the default, as TOML
  std::string doc;      // one line
};
// Every key in section order (docs/config.md lists the same; a test checks it).
std::vector<ConfigKey> config_keys();

}  // namespace e2egs::host::pipeline
