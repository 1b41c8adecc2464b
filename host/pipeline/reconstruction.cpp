#include "host/pipeline/reconstruction.hpp"

#include "engine/error.hpp"
#include "host/edges/edge_init.hpp"
#include "host/gpu/gaussian_densifier.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/chunking.hpp"
#include "host/pipeline/event_data.hpp"
#include "host/pipeline/event_depth.hpp"
#include "host/pipeline/motion_priors.hpp"
#include "host/pipeline/roll_sweep.hpp"
#include "host/pipeline/scene_init.hpp"
#include "host/pipeline/sweep_motion.hpp"
#include "host/train/pose_adam.hpp"
#include "host/train/splat_trainer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <string_view>

namespace e2egs::host::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

// What one stage optimises, over which chunks.
struct StageSpec {
  std::string name;
  size_t first_chunk = 0, last_chunk = 0;  // windows are drawn over these chunks (inclusive)
  uint32_t iterations = 0;
  bool gaussians = true;                   // Gaussians optimised (and densified)
  size_t first_knot = 1, last_knot = 0;    // knots optimised (inclusive)
  double pose_learning_rate = 1e-4;
  bool tracking_mask = false;              // mask pixels the scene does not cover (alpha)
  bool motion_prior = false;               // the constant-velocity prior on last_knot (tracking)
  bool shared_velocity = false;            // knots first..last move at one velocity (init.constant_velocity)
  uint32_t schedule_offset = 0;            // iterations of the same stage before this run (densification schedule)
  bool windows_end_in_last_chunk = false;  // every window ends in last_chunk (tracking; no bound when it is the first)
  double smoothing_scale = 1.0;            // the smoothness prior's weight times this
};

uint32_t capacity_for(const Config& c) {
  return std::max({c.densify.max_gaussians, c.mapping.max_gaussians, c.init.gaussians + c.mapping.new_gaussians});
}

// The chunks cover every event, the last one included.
double chunks_end(const EventStream& events) { return std::nextafter(events.t.back(), INFINITY); }

// The space sweep of a search that wants the focus, not a depth map (the motion and roll sweeps): the
// prior's depth range in 32 planes, every few events voting so that about `rays` do.
EventDepthSettings focus_sweep(const Config& config, size_t events, size_t rays) {
  EventDepthSettings sweep;
  sweep.depth_min = config.init.depth_min;
  sweep.depth_max = config.init.depth_max;
  sweep.planes = 32;
  sweep.event_stride = std::max<uint32_t>(1, uint32_t(events / rays));
  sweep.depth_map = false;
  return sweep;
}

std::vector<double> reference_times(const std::optional<Trajectory>& groundtruth) {
  return groundtruth ? groundtruth->times() : std::vector<double>{};
}

// Every chunk takes a knot and a tracking stage, and one without events is skipped with a warning: with
// more chunks than events most of them hold none, and a mistyped chunk.duration (1e-9) would allocate
// and warn its way through hundreds of millions of them.
void check_chunks_hold_events(const Config& c, const EventStream& events, std::span<const double> reference) {
  const double t_begin = events.t.front(), t_end = chunks_end(events), span = t_end - t_begin;
  const size_t chunks = chunk_count(t_begin, t_end, c.chunk.duration, reference);
  if (chunks <= events.size()) return;
  const std::string source =
      c.chunk.duration > 0
          ? fmt::format("'chunk.duration' ({} s)", c.chunk.duration)
          : fmt::format("'chunk.duration' = 0 (chunks at the ground truth's {} timestamps)", reference.size());
  throw InputError(fmt::format("{} splits the {:.6g} s of events into {} chunks, more than the {} events: most "
                               "chunks would hold none (one event a chunk on average needs chunk.duration >= {:.3g} s)",
                               source, span, chunks, events.size(), span / double(events.size())));
}

}  // namespace

struct Reconstruction::State {
  State(const engine::Context& context_, engine::PipelineCache& cache, const Config& config_,
        const EventStream& events_, const PinholeCamera& camera_, const std::optional<Trajectory>& groundtruth_)
      : context(context_),
        config(config_),
        events(events_),
        camera(camera_),
        boundaries(chunk_boundaries(events_.t.front(), chunks_end(events_), config_.chunk.duration,
                                    reference_times(groundtruth_))),
        groundtruth(groundtruth_),
        trainer(context_, cache, camera_, capacity_for(config_), GradientAccumulation::EntrySlots,
                config_.window.per_iteration, {}, config_.render.tile_size),
        windows(context_, cache, events_, config_.window.per_iteration,
                {float(config_.events.contrast_threshold), float(config_.events.contrast_threshold)}),
        edges(context_, cache, events_, edge_map_params(config_),
              {float(config_.events.contrast_threshold), float(config_.events.contrast_threshold)}),
        pose_adam(PoseAdamSettings{config_.lr.pose}),
        rng(config_.run.seed) {
    sampling.by_count = config.window.mode == WindowMode::Count;
    sampling.dt_min = config.window.dt_min;
    sampling.dt_max = config.window.dt_max;
    sampling.events_min = config.window.events_min;
    sampling.events_max = config.window.events_max;
    mapping_sampling = sampling;
    if (config.window.mapping_events_max > 0) mapping_sampling.events_max = config.window.mapping_events_max;
    if (config.tracking.events_max > 0) sampling.events_max = config.tracking.events_max;
    zero_edges = engine::device_buffer<float>(context, camera.pixels(), "zero edge map");
    engine::upload(context, zero_edges, std::vector<float>(camera.pixels(), 0.0f));
  }

  size_t chunks() const { return boundaries.size() - 1; }
  bool edge_weighted() const { return config.loss.edge && config.loss.beta > 0; }

  uint32_t planned_iterations() const;
  void initialise(const std::function<void(const std::string&)>& warn);
  Eigen::Isometry3d extrapolated_knot(size_t k) const;
  // Knot k at extrapolated_knot(k), kept as constant_velocity_seed (tracking's prior mean).
  void seed_at_constant_velocity(size_t k);
  // Space-sweeps the events of [t0, t1) at the current knots into view `reference` (EMVS,
  // init.event_depth_planes planes over [init.depth_min, init.depth_max]) and slides the Gaussians
  // on its kept pixels along that view's rays to their depth.
  struct SweptPlacement {
    bool swept = false;  // false: the span held fewer than two events
    size_t pixels_kept = 0, moved = 0;
  };
  SweptPlacement place_at_swept_depth(double t0, double t1, const Eigen::Isometry3d& reference, uint32_t fill_radius);
  void place_at_event_depth(size_t init_chunks);
  void place_at_window_depth(size_t last_chunk);
  // Rolls knots first_chunk..last_chunk + 1 at the rate under which the window's events focus best
  // (mapping.roll_sweep_degrees, host/pipeline/roll_sweep.hpp).
  void correct_window_roll(size_t first_chunk, size_t last_chunk);
  void add_tracking_knot(size_t chunk);
  // The ground truth's pose at knot k's time relative to its first pose (knot 0 is the identity).
  Eigen::Isometry3d groundtruth_knot(size_t k) const;
  bool has_groundtruth() const { return groundtruth && !groundtruth->empty(); }
  bool tracking_oracle() const { return config.tracking.groundtruth_oracle && has_groundtruth(); }
  // Knot chunk + 1 against the truth, knot chunk being the truth's (tracking.groundtruth_oracle).
  TrackingError tracking_error(size_t chunk) const;
  void track(size_t chunk, const char* stage);
  void retrack_on_final_map(size_t init_chunks);
  void insert_gaussians(size_t chunk);
  void run_stage(const StageSpec& spec);
  void snapshot();
  void restore();
  void check_explosion(double loss, const StageSpec& spec, uint32_t iteration);
  void dump(const SampledWindow& window, size_t chunk, const std::vector<float>& edge_map);
  std::filesystem::path dump_folder;
  engine::Profiler* profiler = nullptr;  // GPU time per pass of the training loop, when set

  const engine::Context& context;
  Config config;
  const EventStream& events;
  PinholeCamera camera;
  std::vector<double> boundaries;
  std::optional<Trajectory> groundtruth;
  std::optional<DepthImage> groundtruth_depth;
  SplatTrainer trainer;
  WindowMaps windows;
  ChunkEdgeMaps edges;
  PoseAdam pose_adam;
  std::mt19937_64 rng;
  WindowSampling sampling, mapping_sampling;  // tracking's windows, and those of stages fitting the Gaussians
  engine::Buffer zero_edges;
  KnotTrajectory trajectory;
  Eigen::Isometry3d constant_velocity_seed = Eigen::Isometry3d::Identity();  // the last seeded knot's
  double scene_scale = 1.0;

  // Last good state.
  KnotTrajectory good_trajectory;
  std::vector<shared::GaussianParams> good_gaussians;

  std::vector<StageStatistics> stages;
  std::vector<LossSample> losses;
  std::deque<double> recent_losses;  // of iterations that compared pixels: run.divergence_factor's reference
  uint32_t iterations_done = 0, iterations_planned = 0;
  uint32_t last_window_index = 0;
  bool knots_known = false;  // the initial knots come from the oracle or the motion sweep, not the identity
  std::optional<SweepMotionResult> initial_motion;
  std::vector<WindowDepth> window_depths;
  std::vector<RollSweep> roll_sweeps;
  std::vector<Insertion> insertions;
  std::vector<TrackingError> oracle_errors, retrack_errors;
  uint64_t events_used = 0;
  // Where the rates behind events/s and the ETA start: after the run's first iteration, which also
  // builds the pipelines (seconds on lavapipe) and follows the one-off motion sweep, so that neither
  // is extrapolated over the rest of the run.
  struct RateStart {
    Clock::time_point time;
    uint32_t iterations = 0;
    uint64_t events = 0;
  };
  std::optional<RateStart> rate_start;
  size_t current_chunk = 0;

  std::function<bool()> interrupted;
  std::function<void(const Progress&)> progress;
  std::function<void(const std::string&)> warn;
};

uint32_t Reconstruction::State::planned_iterations() const {
  const Config& c = config;
  const size_t n = chunks(), init = std::min<size_t>(c.init.chunks, n);
  uint64_t total = c.init.iterations + (c.init.event_depth && !knots_known ? c.init.event_depth_iterations : 0);
  for (size_t chunk = init; chunk < n; ++chunk) {
    total += c.tracking.iterations;
    if (c.mapping.every > 0 && (chunk + 1 - init) % c.mapping.every == 0) total += c.mapping.iterations;
    if (c.mapping.global_every > 0 && (chunk + 1) % c.mapping.global_every == 0) total += c.mapping.global_iterations;
  }
  total += c.mapping.final_iterations;
  if (c.tracking.retrack_final && has_groundtruth()) total += uint64_t{c.tracking.iterations} * (n - init);
  return static_cast<uint32_t>(std::min<uint64_t>(total, UINT32_MAX));
}

// Adam bounds each step, so an optimisation that blows up (colours, opacities, a pose thrown off
// the map) usually stays finite: its loss grows by orders of magnitude instead.
void Reconstruction::State::check_explosion(double loss, const StageSpec& spec, uint32_t iteration) {
  constexpr size_t kReferenceLosses = 100, kMinimumLosses = 10;
  const double factor = config.run.divergence_factor;
  if (factor > 0 && recent_losses.size() >= kMinimumLosses) {
    std::vector<double> sorted(recent_losses.begin(), recent_losses.end());
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    if (loss > factor * median) {
      restore();
      throw DivergenceError(fmt::format("{} stage, chunk {} of {}, iteration {} of {}: the loss {:.6g} is {:.3g} times "
                                        "the median of the run's last {} ({:.6g}), above run.divergence_factor = {}; "
                                        "the state before the stage is kept",
                                        spec.name, current_chunk + 1, chunks(), iteration + 1, spec.iterations, loss,
                                        loss / median, recent_losses.size(), median, factor));
    }
  }
  recent_losses.push_back(loss);
  if (recent_losses.size() > kReferenceLosses) recent_losses.pop_front();
}

void Reconstruction::State::snapshot() {
  good_trajectory = trajectory;
  good_gaussians = trainer.model().download();
}

void Reconstruction::State::restore() {
  trajectory = good_trajectory;
  trainer.model().upload(good_gaussians);
}

// Inspection images of one window: the render at its end, measured E, synthesised E_hat, the edge
// map, and the edge-weighted squared error (1 + beta M)(E_hat - E)^2.
void Reconstruction::State::dump(const SampledWindow& window, size_t chunk, const std::vector<float>& edge_map) {
  namespace fs = std::filesystem;
  fs::create_directories(dump_folder);
  const std::string stem = (dump_folder / fmt::format("iter_{:06d}_chunk_{:04d}", iterations_done, chunk)).string();
  const uint32_t W = camera.width, H = camera.height;
  const std::vector<float> events_hat = trainer.last_events_hat();
  const SplatImages view = trainer.render(trajectory.pose_at(window.t1), float(config.render.background));
  const uint32_t last = last_window_index;
  const std::vector<float> e = windows.download_map(last);
  std::vector<float> error(e.size());
  const double beta = edge_weighted() ? config.loss.beta : 0.0;
  for (size_t k = 0; k < e.size(); ++k) {
    const double d = events_hat[k] - e[k];
    error[k] = float((1.0 + beta * (edge_map.empty() ? 0.0 : edge_map[k])) * d * d);
  }
  write_image(stem + "_render.png", W, H, 1, view.intensity);
  write_signed_map(stem + "_events.png", W, H, e);
  write_signed_map(stem + "_synthesised.png", W, H, events_hat);
  if (!edge_map.empty()) write_image(stem + "_edges.png", W, H, 1, edge_map);
  float peak = 0.0f;
  for (float v : error) peak = std::max(peak, v);
  for (float& v : error) v = peak > 0 ? v / peak : 0.0f;
  write_image(stem + "_error.png", W, H, 1, error);
}

void Reconstruction::State::initialise(const std::function<void(const std::string&)>& warn_) {
  const size_t init_chunks = std::max<size_t>(1, std::min<size_t>(config.init.chunks, chunks()));
  const bool oracle = (config.init.groundtruth_poses || config.tracking.groundtruth_oracle) && has_groundtruth();
  if (config.init.groundtruth_poses && !oracle) warn_("init.groundtruth_poses: no ground truth; the knots start at identity");
  if ((config.tracking.groundtruth_oracle || config.tracking.retrack_final) && !has_groundtruth())
    warn_("tracking.groundtruth_oracle / retrack_final: no ground truth; nothing is compared");
  for (size_t k = 0; k <= init_chunks; ++k)
    trajectory.add_knot(boundaries[k], oracle ? groundtruth_knot(k) : Eigen::Isometry3d::Identity());
  knots_known = oracle;
  if (config.init.motion == InitMotion::Sweep && !oracle) {
    const auto [first, last] = events.index_range(boundaries[0], boundaries[init_chunks]);
    SweepMotionSettings search;
    search.sweep = focus_sweep(config, last - first, 50000);  // a few hundred evaluations
    search.unit = boundaries[1] - boundaries[0];
    search.max_evaluations = config.init.motion_evaluations;
    initial_motion = sweep_motion(events, first, last, camera, boundaries[0], search);
    for (size_t k = 1; k <= init_chunks; ++k)
      trajectory.set_knot(k, se3_exp((boundaries[k] - boundaries[0]) * initial_motion->twist));
    knots_known = true;
  }

  std::vector<shared::GaussianParams> gaussians;
  if (config.init.mode == InitMode::Edge) {
    const auto& entry = edges.get(0, boundaries[0], boundaries[1], profiler);
    if (!entry.valid) warn_(fmt::format("chunk 0 gave no edge map ({}): the initialisation is random", entry.problem));
    const PinholeIntrinsics intrinsics{camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height};
    const GaussianInit init = edge_guided_init(entry.map, intrinsics, Eigen::Isometry3d::Identity(),
                                               edge_init_params(config));
    if (init.no_edges) warn_("the edge map has no edge point: every initial Gaussian is random");
    gaussians = to_params(init);
    // Brightness differences belong on edges: only the edge Gaussians get the f_dc spread, so the
    // smooth regions start uniform (and, at the background's grey, produce no events).
    if (config.init.f_dc_spread > 0) {
      std::uniform_real_distribution<float> spread(-float(config.init.f_dc_spread), float(config.init.f_dc_spread));
      for (size_t i = 0; i < gaussians.size(); ++i)
        if (init.source[i] >= 0) gaussians[i].f_dc += spread(rng);
    }
  } else {
    gaussians = random_cube(config.init.gaussians, config.init.random_extent, config.edge_init.opacity, config.run.seed);
  }
  if (config.init.groundtruth_depth) {
    if (!groundtruth_depth) {
      warn_("init.groundtruth_depth: no ground-truth depth; the Gaussians keep their sampled depths");
    } else {
      const size_t moved = place_at_depth(gaussians, camera, *groundtruth_depth);
      if (moved == 0) warn_("init.groundtruth_depth: no Gaussian projects onto a pixel of known depth");
    }
  }
  trainer.model().upload(gaussians);
  scene_scale = median_depth(gaussians, Eigen::Isometry3d::Identity());
  if (config.lr.pose_translation_depth > 0) pose_adam.set_translation_scale(config.lr.pose_translation_depth * scene_scale);
  iterations_planned = planned_iterations();
  snapshot();
}

Eigen::Isometry3d Reconstruction::State::extrapolated_knot(size_t k) const {
  // Knot k at constant velocity from knots k - 2 and k - 1 (or a copy of knot k - 1), the rotation rate's
  // trend carried on where tracking.seed_rotation_trend asks for it and the knots reach back far enough.
  if (!config.tracking.constant_velocity || k < 2) return trajectory.knot(k - 1);
  const double ratio = (boundaries[k] - boundaries[k - 1]) / (trajectory.time(k - 1) - trajectory.time(k - 2));
  Vector6d eta = se3_log(trajectory.knot(k - 1) * trajectory.knot(k - 2).inverse(Eigen::Isometry));
  const uint32_t trend_chunks = config.tracking.seed_rotation_trend_chunks;
  if (config.tracking.seed_rotation_trend > 0 && k >= trend_chunks + 2) {
    const Vector6d earlier =
        se3_log(trajectory.knot(k - 1 - trend_chunks) * trajectory.knot(k - 2 - trend_chunks).inverse(Eigen::Isometry));
    eta = rotation_trend_step(eta, earlier, config.tracking.seed_rotation_trend, trend_chunks);
  }
  return roll_decayed_step(se3_exp(ratio * eta), config.tracking.seed_roll_decay) * trajectory.knot(k - 1);
}

void Reconstruction::State::seed_at_constant_velocity(size_t k) {
  constant_velocity_seed = extrapolated_knot(k);
  trajectory.set_knot(k, constant_velocity_seed);
  pose_adam.reset(k);
}

Reconstruction::State::SweptPlacement Reconstruction::State::place_at_swept_depth(double t0, double t1,
                                                                                  const Eigen::Isometry3d& reference,
                                                                                  uint32_t fill_radius) {
  const auto [first, last] = events.index_range(t0, t1);
  if (last - first < 2) return {};
  EventDepthSettings sweep;
  sweep.depth_min = config.init.depth_min;
  sweep.depth_max = config.init.depth_max;
  sweep.planes = config.init.event_depth_planes;
  sweep.fill_radius = fill_radius;
  const EventDepthResult swept = event_depth(
      events, first, last, camera, [&](double t) { return trajectory.pose_at(t); }, reference, sweep);
  SweptPlacement placed{true, swept.pixels_kept, 0};
  if (swept.pixels_kept > 0) {
    std::vector<shared::GaussianParams> gaussians = trainer.model().download();
    placed.moved = place_at_depth(gaussians, camera, swept.depth, reference);
    trainer.model().upload(gaussians);
  }
  return placed;
}

void Reconstruction::State::place_at_event_depth(size_t init_chunks) {
  // Knot 0 is the identity, the first view.
  const SweptPlacement placed = place_at_swept_depth(boundaries[0], boundaries[init_chunks], trajectory.knot(0), 0);
  if (warn && placed.moved == 0)
    warn(fmt::format("init.event_depth: the sweep kept {} of {} pixels and moved no Gaussian (too little parallax?)",
                     placed.pixels_kept, camera.pixels()));
}

void Reconstruction::State::place_at_window_depth(size_t last_chunk) {
  const size_t span = std::min<size_t>(config.mapping.event_depth_chunks, last_chunk + 1);
  const double t0 = boundaries[last_chunk + 1 - span], t1 = boundaries[last_chunk + 1];
  // The middle view sees most of what the span's events saw (the motion search's reason too).
  const SweptPlacement placed =
      place_at_swept_depth(t0, t1, trajectory.pose_at(0.5 * (t0 + t1)), config.mapping.event_depth_fill);
  if (placed.swept) window_depths.push_back({last_chunk, t0, t1, placed.pixels_kept, placed.moved});
}

void Reconstruction::State::correct_window_roll(size_t first_chunk, size_t last_chunk) {
  const double t0 = boundaries[first_chunk], t1 = boundaries[last_chunk + 1];
  const auto [first, last] = events.index_range(t0, t1);
  if (last - first < 2) return;
  RollSweepSettings settings;
  settings.sweep = focus_sweep(config, last - first, 100000);
  settings.max_rate = config.mapping.roll_sweep_degrees * M_PI / 180.0;
  settings.evaluations = config.mapping.roll_sweep_evaluations;
  const RollSweepResult found = sweep_roll_rate(events, first, last, camera, trajectory, first_chunk, last_chunk + 1,
                                                0.5 * (t0 + t1), settings);
  if (found.rate != 0.0) trajectory = rolled(trajectory, first_chunk, last_chunk + 1, found.rate);
  roll_sweeps.push_back({last_chunk, t0, t1, found.rate, found.focus_before, found.focus});
}

void Reconstruction::State::add_tracking_knot(size_t chunk) {
  const size_t k = chunk + 1;  // the knot at the chunk's end, after knots 0..chunk
  trajectory.add_knot(boundaries[k], trajectory.knot(k - 1));
  seed_at_constant_velocity(k);
}

Eigen::Isometry3d Reconstruction::State::groundtruth_knot(size_t k) const {
  const Eigen::Isometry3d T_wc0 = groundtruth->pose_at(boundaries[0], OutOfRange::Clamp);
  return (T_wc0.inverse(Eigen::Isometry) * groundtruth->pose_at(boundaries[k], OutOfRange::Clamp)).inverse(Eigen::Isometry);
}

Reconstruction::TrackingError Reconstruction::State::tracking_error(size_t chunk) const {
  const size_t k = chunk + 1;
  const Eigen::Isometry3d truth_inverse = groundtruth_knot(k).inverse(Eigen::Isometry);
  return {chunk, se3_log(trajectory.knot(k) * truth_inverse), se3_log(constant_velocity_seed * truth_inverse),
          se3_log(groundtruth_knot(k) * groundtruth_knot(k - 1).inverse(Eigen::Isometry))};
}

void Reconstruction::State::track(size_t chunk, const char* stage) {
  const auto [first, last] = events.index_range(boundaries[chunk], boundaries[chunk + 1]);
  if (last - first < 2) {
    if (warn && std::string_view(stage) == "tracking")  // said once, not again by the re-tracking
      warn(fmt::format("chunk {} of {} ([{:.6f}, {:.6f}) s) has no events: its pose continues at constant velocity",
                       chunk + 1, chunks(), boundaries[chunk], boundaries[chunk + 1]));
    return;
  }
  // Windows may reach back over chunks whose knots stay; each one ends in the new chunk.
  const size_t reach = std::min<size_t>(config.tracking.window_chunks, chunk + 1);
  StageSpec spec{stage, chunk + 1 - reach, chunk, config.tracking.iterations, false, chunk + 1, chunk + 1,
                 config.tracking.lr_pose, true, true};
  spec.windows_end_in_last_chunk = true;
  run_stage(spec);
}

void Reconstruction::State::retrack_on_final_map(size_t init_chunks) {
  // The run's trajectory is what the caller writes, whatever happens here (Ctrl-C included).
  const KnotTrajectory estimate = trajectory;
  struct Restore {
    State& s;
    const KnotTrajectory& kept;
    ~Restore() { s.trajectory = s.good_trajectory = kept; }
  } restore_on_exit{*this, estimate};
  for (size_t k = 0; k <= init_chunks; ++k) trajectory.set_knot(k, groundtruth_knot(k));
  for (size_t chunk = init_chunks; chunk < chunks(); ++chunk) {
    current_chunk = chunk;
    const size_t k = chunk + 1;
    seed_at_constant_velocity(k);
    track(chunk, "retrack");
    retrack_errors.push_back(tracking_error(chunk));
    trajectory.set_knot(k, groundtruth_knot(k));
  }
}

void Reconstruction::State::insert_gaussians(size_t chunk) {
  if (config.mapping.new_gaussians == 0) return;
  GaussianModel& model = trainer.model();
  const uint32_t room = model.capacity() - model.count();
  const uint32_t wanted = std::min(config.mapping.new_gaussians, room);
  Insertion& record = insertions.emplace_back(Insertion{chunk, room, 0, 0});
  if (wanted == 0) return;
  const double t = 0.5 * (boundaries[chunk] + boundaries[chunk + 1]);
  const Eigen::Isometry3d T_cw = trajectory.pose_at(t);
  const SplatImages view = trainer.render(T_cw, float(config.render.background));

  // Where the scene is thin: alpha below the threshold, edge pixels of the chunk first.
  const ScalarMap* edge_map = nullptr;
  if (config.init.mode == InitMode::Edge || edge_weighted())
    edge_map = &edges.get(chunk, boundaries[chunk], boundaries[chunk + 1], profiler).map;
  std::vector<std::pair<double, uint32_t>> candidates;  // (priority, pixel)
  DepthImage covered{camera.width, camera.height, std::vector<float>(view.alpha.size(), 0.0f)};  // 0: not covered
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (uint32_t i = 0; i < view.alpha.size(); ++i) {
    if (view.alpha[i] > 0.5f) covered.depth[i] = view.depth[i] / view.alpha[i];
    if (!(view.alpha[i] < config.mapping.new_alpha_threshold)) continue;
    const double edge = edge_map ? edge_map->values[i] : 0.0;
    candidates.push_back({(edge > config.edge_init.edge_threshold ? 1.0 : 0.0) + u(rng), i});
  }
  record.candidates = static_cast<uint32_t>(candidates.size());
  if (candidates.empty()) return;
  const uint32_t n = std::min<uint32_t>(wanted, static_cast<uint32_t>(candidates.size()));
  record.added = n;
  std::partial_sort(candidates.begin(), candidates.begin() + n, candidates.end(), std::greater<>());
  const uint32_t radius = config.mapping.new_depth_radius;
  const double view_depth = radius == 0 ? median_depth_near(covered, 0, 0, 0) : 0.0;  // one median for all

  std::vector<shared::GaussianParams> params;
  params.reserve(n);
  const Eigen::Isometry3d T_wc = T_cw.inverse(Eigen::Isometry);
  std::normal_distribution<double> jitter(0.0, 0.2);
  const float logit = static_cast<float>(std::log(config.edge_init.opacity / (1.0 - config.edge_init.opacity)));
  for (uint32_t k = 0; k < n; ++k) {
    const uint32_t pixel = candidates[k].second;
    const double px = pixel % camera.width + u(rng) - 0.5, py = pixel / camera.width + u(rng) - 0.5;
    const double near =
        radius == 0 ? view_depth : median_depth_near(covered, pixel % camera.width, pixel / camera.width, radius);
    const double d = (near > 0.0 ? near : scene_scale) * std::exp(jitter(rng));
    const Eigen::Vector3d X = T_wc * Eigen::Vector3d(d * (px - camera.cx) / camera.fx, d * (py - camera.cy) / camera.fy, d);
    shared::GaussianParams g{};
    g.mean_x = float(X.x()), g.mean_y = float(X.y()), g.mean_z = float(X.z());
    g.log_scale_x = g.log_scale_y = g.log_scale_z = float(std::log(1.5 * d / camera.fx));
    g.rot_w = 1.0f;
    g.opacity_logit = logit;
    g.f_dc = float(config.edge_init.f_dc);
    params.push_back(g);
  }
  model.append(params);
}

void Reconstruction::State::run_stage(const StageSpec& spec) {
  if (spec.iterations == 0) return;
  const auto stage_start = Clock::now();
  const double span_t0 = boundaries[spec.first_chunk], span_t1 = boundaries[spec.last_chunk + 1];
  windows.make_resident(span_t0, span_t1);
  edges.keep_only(spec.first_chunk, spec.last_chunk);
  snapshot();

  TrainingStepSettings settings;
  settings.loss.transform = config.loss.log == LossLog::Log ? IntensityTransform::Log : IntensityTransform::LinLog;
  settings.loss.beta = edge_weighted() ? float(config.loss.beta) : 0.0f;
  settings.loss.lambda = float(config.loss.lambda);
  settings.loss.blur_share = float(config.loss.blur_share);
  settings.loss.border = config.loss.border;
  settings.loss.alpha_threshold = spec.tracking_mask ? float(config.loss.alpha_threshold) : 0.0f;
  settings.background = float(config.render.background);
  settings.update_gaussians = spec.gaussians;
  settings.density_statistics = spec.gaussians && config.densify.every > 0;
  settings.first_knot = spec.first_knot;
  settings.last_knot = spec.last_knot;
  // Shared velocity: knot k = Exp(s_k xi) T_anchor with s_k the time from the anchor in units of the
  // first segment; V = Exp(xi) takes the Adam steps (gradient sum_k s_k g_k, the first-order pull-back
  // of the knots' left perturbations), and the knots are set from it after each step.
  const bool shared_velocity =
      spec.shared_velocity && spec.first_knot >= 1 && spec.first_knot <= spec.last_knot && !tracking_oracle();
  const size_t anchor = spec.first_knot - 1;
  Eigen::Isometry3d velocity = Eigen::Isometry3d::Identity();
  // Tracking's steps stay Adam's; the stages at lr.pose take lr.pose_epsilon.
  settings.pose_epsilon = spec.motion_prior ? PoseAdamSettings{}.epsilon : config.lr.pose_epsilon;
  PoseAdamSettings velocity_settings = pose_adam.settings();
  velocity_settings.learning_rate = spec.pose_learning_rate;
  velocity_settings.epsilon = settings.pose_epsilon;
  PoseAdam velocity_adam(velocity_settings);
  auto span_of = [&](size_t k) {
    return (trajectory.time(k) - trajectory.time(anchor)) / (trajectory.time(anchor + 1) - trajectory.time(anchor));
  };
  auto set_shared_knots = [&] {
    const Vector6d xi = se3_log(velocity);
    for (size_t k = spec.first_knot; k <= spec.last_knot; ++k)
      trajectory.set_knot(k, se3_exp(span_of(k) * xi) * trajectory.knot(anchor));
  };
  if (shared_velocity) {
    velocity = trajectory.knot(anchor + 1) * trajectory.knot(anchor).inverse(Eigen::Isometry);
    set_shared_knots();
    settings.first_knot = 1, settings.last_knot = 0;  // the trainer leaves the knots to V
  }
  settings.pose_learning_rate = spec.pose_learning_rate;
  // The tracking oracle builds the map at the true poses: only tracking moves a knot, and the truth replaces it.
  const bool oracle_frees_this = spec.name == "final" && config.tracking.oracle_free_final;
  if (tracking_oracle() && !spec.motion_prior && !oracle_frees_this) settings.pose_learning_rate = 0.0;
  if (settings.pose_learning_rate == 0.0) settings.first_knot = 1, settings.last_knot = 0;  // the poses stay
  if (spec.motion_prior && config.tracking.prior_weight > 0) {
    const Matrix6d precision =
        motion_prior_precision(config.tracking.prior_weight, config.tracking.prior_sigma_translation,
                               config.tracking.prior_sigma_rotation, config.tracking.prior_flow_stiffness, scene_scale);
    // The seed's step from the knot before it: the direction of travel whose speed the prior holds.
    const Eigen::Vector3d step =
        spec.last_knot >= 1 ? Eigen::Vector3d((constant_velocity_seed *
                                               trajectory.knot(spec.last_knot - 1).inverse(Eigen::Isometry))
                                                  .translation())
                            : Eigen::Vector3d::Zero();
    const Matrix6d held = speed_held_precision(precision, step, config.tracking.prior_heading_stiffness,
                                               config.tracking.prior_rotation_stiffness);
    settings.pose_priors.push_back(
        {spec.last_knot, constant_velocity_seed, roll_scaled_precision(held, config.tracking.prior_roll_stiffness)});
  }
  // Every other stage that moves knots may hold them to their neighbours' geodesic (re-centred
  // each iteration, as the knots move).
  const double smoothing_weight = config.mapping.smoothing_weight * spec.smoothing_scale;
  const SmoothingReach smoothing_reach{config.mapping.smoothing_heading_reach, config.mapping.smoothing_speed_reach,
                                       config.mapping.smoothing_rotation_reach, config.mapping.smoothing_roll_reach};
  const bool smoothing = !spec.motion_prior && smoothing_weight > 0 && settings.first_knot <= settings.last_knot;
  const Matrix6d smoothing_precision =
      smoothing ? roll_scaled_precision(
                      motion_prior_precision(smoothing_weight, config.tracking.prior_sigma_translation,
                                             config.tracking.prior_sigma_rotation,
                                             config.mapping.smoothing_flow_stiffness, scene_scale),
                      config.mapping.smoothing_roll_stiffness)
                : Matrix6d::Zero();
  settings.adam.lr_means = float(config.lr.means * scene_scale);
  settings.adam.lr_log_scales = float(config.lr.log_scales);
  settings.adam.lr_rotation = float(config.lr.rotation);
  settings.adam.lr_opacity = float(config.lr.opacity);
  settings.adam.lr_f_dc = float(config.lr.f_dc);
  settings.adam.opacity_decay = float(config.lr.opacity_decay);

  DensifySettings densify;
  densify.scene_extent = float(scene_scale);
  densify.gradient_threshold = float(config.densify.grad_threshold);
  densify.percent_dense = float(config.densify.percent_dense);
  densify.min_opacity = float(config.densify.min_opacity);
  densify.max_world_scale_fraction = float(config.densify.prune_scale);
  densify.max_count = config.densify.max_gaussians;

  std::vector<SampledWindow> sampled;
  std::vector<engine::BufferRange> edge_ranges;
  double loss = 0.0;
  const WindowSampling& window_sampling = spec.gaussians ? mapping_sampling : sampling;
  uint64_t windows_drawn = 0, longest_window = 0, pixels_compared = 0;
  uint32_t iterations_run = 0;
  for (uint32_t it = 0; it < spec.iterations; ++it) {
    if (interrupted && interrupted()) throw Interrupted();
    // A diagnostic fault (run.inject_nan_at): no valid input makes the optimisation diverge on demand,
    // and the divergence handling below is otherwise untestable end to end.
    if (config.run.inject_nan_at != 0 && iterations_done + uint64_t{1} == config.run.inject_nan_at) {
      Eigen::Isometry3d diverged = trajectory.knot(spec.last_knot);
      diverged.translation().x() = std::numeric_limits<double>::quiet_NaN();
      trajectory.set_knot(spec.last_knot, diverged);
    }
    if (config.run.inject_explosion_at != 0 && iterations_done + uint64_t{1} == config.run.inject_explosion_at) {
      std::vector<shared::GaussianParams> exploded = trainer.model().download();
      for (size_t i = 0; i < exploded.size(); ++i) exploded[i].f_dc = i % 2 ? 3.5e29f : -3.5e29f;
      trainer.model().upload(exploded);
    }
    sampled.clear();
    edge_ranges.clear();
    for (uint32_t k = 0; k < config.window.per_iteration; ++k) {
      const auto w = sample_window(events, span_t0, span_t1, window_sampling, rng,
                                   spec.windows_end_in_last_chunk ? boundaries[spec.last_chunk] : span_t0);
      if (!w) break;
      sampled.push_back(*w);
      events_used += w->events.end - w->events.begin;
      windows_drawn += 1;
      longest_window = std::max<uint64_t>(longest_window, w->events.end - w->events.begin);
      if (settings.loss.beta > 0) {
        const double mid = 0.5 * (w->t0 + w->t1);
        const size_t chunk = std::min<size_t>(
            spec.last_chunk,
            std::max<size_t>(spec.first_chunk,
                             static_cast<size_t>(std::upper_bound(boundaries.begin(), boundaries.end(), mid) -
                                                 boundaries.begin()) - 1));
        edge_ranges.push_back(
            engine::BufferRange(edges.get(chunk, boundaries[chunk], boundaries[chunk + 1], profiler).device));
      } else {
        edge_ranges.push_back(engine::BufferRange(zero_edges));
      }
    }
    if (sampled.empty()) {
      if (warn) warn(fmt::format("{}: no events in [{:.6f}, {:.6f}) s, stage skipped", spec.name, span_t0, span_t1));
      break;
    }
    if (smoothing)
      settings.pose_priors = smoothness_priors(trajectory, settings.first_knot, settings.last_knot, smoothing_precision,
                                               config.mapping.smoothing_cross_stiffness, smoothing_reach);
    const auto batch = windows.accumulate(sampled, edge_ranges, profiler);
    const TrainingStepReport report = trainer.step(batch, trajectory, pose_adam, settings, profiler);
    last_window_index = static_cast<uint32_t>(sampled.size() - 1);
    if (!report.finite) {
      restore();
      throw DivergenceError(fmt::format("{} stage, chunk {} of {}, iteration {} of {}: the loss or a gradient is "
                                        "not finite; the state before the stage is kept",
                                        spec.name, current_chunk + 1, chunks(), it + 1, spec.iterations));
    }
    if (report.pixels > 0) check_explosion(report.loss, spec, it);
    pixels_compared += report.pixels;
    ++iterations_run;
    if (shared_velocity) {
      Vector6d g = Vector6d::Zero();
      for (size_t k = spec.first_knot; k <= spec.last_knot; ++k) g += span_of(k) * report.knot_gradients[k];
      velocity_adam.step(0, g, velocity);
      set_shared_knots();
    }
    loss = report.loss;
    ++iterations_done;
    if (!rate_start) rate_start = RateStart{Clock::now(), iterations_done, events_used};
    if (config.run.dump_every > 0 && !dump_folder.empty() && iterations_done % config.run.dump_every == 0) {
      const SampledWindow& w = sampled.back();
      const size_t chunk = static_cast<size_t>(std::upper_bound(boundaries.begin(), boundaries.end(), w.t0) -
                                               boundaries.begin()) - 1;
      std::vector<float> edge_map;
      if (settings.loss.beta > 0) {
        const auto& entry = edges.get(chunk, boundaries[chunk], boundaries[chunk + 1]);
        edge_map.assign(entry.map.values.begin(), entry.map.values.end());
      }
      dump(w, chunk, edge_map);
    }
    losses.push_back({spec.name, iterations_done, loss});
    if (spec.gaussians) {
      const uint32_t done = spec.schedule_offset + it + 1;
      if (config.densify.every > 0 && done % config.densify.every == 0 && done <= config.densify.until)
        trainer.densify(densify, config.run.seed, profiler);
      if (config.densify.opacity_reset_every > 0 && trainer.gaussian_steps() % config.densify.opacity_reset_every == 0)
        trainer.reset_opacity(0.01f);
    }
    if (progress && (it % 10 == 0 || it + 1 == spec.iterations)) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - rate_start->time).count();
      const uint32_t timed = iterations_done - rate_start->iterations;
      Progress p;
      p.stage = spec.name;
      p.chunk = current_chunk;
      p.chunks = chunks();
      p.iteration = it + 1;
      p.iterations = spec.iterations;
      p.loss = loss;
      p.events_per_second = timed > 0 && elapsed > 0 ? double(events_used - rate_start->events) / elapsed : 0.0;
      p.eta_seconds = timed > 0 ? elapsed / timed * (iterations_planned - std::min(iterations_planned, iterations_done))
                                : -1.0;
      p.gaussians = trainer.model().count();
      progress(p);
    }
  }
  // A map that covers no pixel yet (alpha at most loss.alpha_threshold everywhere) gives the stage
  // no loss and no gradient: it would change nothing without saying so.
  if (warn && iterations_run > 0 && pixels_compared == 0)
    warn(fmt::format("{} stage, chunk {} of {}: no pixel passed the loss's mask in {} iterations (rendered alpha "
                     "above loss.alpha_threshold = {}, {} px border), so the stage had no loss and no gradient",
                     spec.name, current_chunk + 1, chunks(), iterations_run, config.loss.alpha_threshold,
                     config.loss.border));
  auto it = std::find_if(stages.begin(), stages.end(), [&](const StageStatistics& s) { return s.name == spec.name; });
  if (it == stages.end()) it = stages.insert(stages.end(), StageStatistics{spec.name});
  it->runs += 1;
  it->iterations += spec.iterations;
  it->seconds += std::chrono::duration<double>(Clock::now() - stage_start).count();
  it->windows += windows_drawn;
  it->longest_window_events = std::max(it->longest_window_events, longest_window);
  snapshot();
}

Reconstruction::Reconstruction(const engine::Context& context, engine::PipelineCache& cache, const Config& config,
                               const EventStream& events, const PinholeCamera& camera,
                               const std::optional<Trajectory>& groundtruth) {
  if (events.size() < 2) throw std::invalid_argument("the event stream holds fewer than two events");
  if (events.sensor.width != camera.width || events.sensor.height != camera.height)
    throw std::invalid_argument(fmt::format("sensor {}x{} and camera {}x{} differ", events.sensor.width,
                                            events.sensor.height, camera.width, camera.height));
  check_chunks_hold_events(config, events, reference_times(groundtruth));
  try {
    state_ = std::make_unique<State>(context, cache, config, events, camera, groundtruth);
  } catch (const engine::VulkanError&) {
    throw;
  } catch (const engine::EngineError& e) {
    // A buffer past the device's limits: say which figures of the run size them.
    throw engine::EngineError(fmt::format("{} (this run sizes its buffers for {} events and up to {} Gaussians, "
                                          "the largest of densify.max_gaussians, mapping.max_gaussians and "
                                          "init.gaussians + mapping.new_gaussians)",
                                          e.what(), events.size(), capacity_for(config)));
  }
}

Reconstruction::~Reconstruction() = default;

void Reconstruction::run(const std::function<bool()>& interrupted, const std::function<void(const Progress&)>& progress,
                         const std::function<void(const std::string&)>& warn) {
  State& s = *state_;
  s.interrupted = interrupted;
  s.progress = progress;
  s.warn = warn;
  const Config& c = s.config;
  s.initialise(warn);
  const size_t n = s.chunks();
  const size_t init_chunks = s.trajectory.size() - 1;
  // With informative initial knots the depth can be swept before the initialisation; from the
  // identity only after it has moved the knots, and the initialisation then runs again.
  if (c.init.event_depth && s.knots_known) s.place_at_event_depth(init_chunks);
  const double init_pose_rate = c.lr.pose * c.lr.init_pose_scale;

  if (c.init.growing && !c.init.groundtruth_poses && !s.tracking_oracle()) {
    uint32_t done = 0;
    for (size_t phase = 1; phase <= init_chunks; ++phase) {
      if (phase >= 2) s.seed_at_constant_velocity(phase);
      const uint32_t iterations = uint32_t(uint64_t{c.init.iterations} * phase / init_chunks) - done;
      StageSpec spec{"init", 0, phase - 1, iterations, true, 1, phase, init_pose_rate, false, false,
                     c.init.constant_velocity};
      spec.schedule_offset = done;
      s.run_stage(spec);
      done += iterations;
    }
  } else {
    s.run_stage({"init", 0, init_chunks - 1, c.init.iterations, true, 1, init_chunks, init_pose_rate, false, false,
                 c.init.constant_velocity});
  }
  if (c.init.event_depth && !s.knots_known) {
    s.place_at_event_depth(init_chunks);
    StageSpec spec{"init", 0, init_chunks - 1, c.init.event_depth_iterations, true, 1, init_chunks, init_pose_rate};
    spec.schedule_offset = c.init.iterations;
    s.run_stage(spec);
  }
  // Knot 0 is always held (it fixes the frame); with mapping.hold_initial_knots the initial ones too.
  const size_t first_movable_knot = c.mapping.hold_initial_knots ? init_chunks + 1 : 1;
  for (size_t chunk = init_chunks; chunk < n; ++chunk) {
    s.current_chunk = chunk;
    s.add_tracking_knot(chunk);
    s.track(chunk, "tracking");
    if (s.tracking_oracle()) {
      s.oracle_errors.push_back(s.tracking_error(chunk));
      s.trajectory.set_knot(chunk + 1, s.groundtruth_knot(chunk + 1));
    }
    if (c.mapping.every > 0 && (chunk + 1 - init_chunks) % c.mapping.every == 0) {
      const size_t first_chunk = chunk + 1 >= c.mapping.window_chunks ? chunk + 1 - c.mapping.window_chunks : 0;
      // It feeds the bundle adjustment; without one it would only move the map unchecked.
      if (c.mapping.roll_sweep_degrees > 0 && c.mapping.iterations > 0) s.correct_window_roll(first_chunk, chunk);
      if (c.mapping.event_depth_chunks > 0 && c.mapping.iterations > 0) s.place_at_window_depth(chunk);
      s.insert_gaussians(chunk);
      // Knot k starts chunk k: the window's knots run from first_chunk to chunk + 1. Past chunk + 1 no
      // knot moves.
      const size_t first_free_knot = std::max<size_t>(first_movable_knot, first_chunk + c.mapping.held_knots);
      s.run_stage({"mapping", first_chunk, chunk, c.mapping.iterations, true, first_free_knot, chunk + 1, c.lr.pose,
                   false});
    }
    if (c.mapping.global_every > 0 && (chunk + 1) % c.mapping.global_every == 0 && chunk + 1 < n)
      s.run_stage({"global", 0, chunk, c.mapping.global_iterations, true, first_movable_knot, chunk + 1, c.lr.pose,
                   false});
  }
  s.current_chunk = n - 1;
  StageSpec final_stage{"final", 0, n - 1, c.mapping.final_iterations, true, first_movable_knot, n, c.lr.pose, false};
  final_stage.smoothing_scale = c.mapping.final_smoothing_scale;
  s.run_stage(final_stage);
  if (c.tracking.retrack_final && s.has_groundtruth()) s.retrack_on_final_map(init_chunks);
}

void Reconstruction::set_dump_folder(const std::filesystem::path& folder) { state_->dump_folder = folder; }
void Reconstruction::set_profiler(engine::Profiler* profiler) { state_->profiler = profiler; }
void Reconstruction::set_groundtruth_depth(DepthImage depth) { state_->groundtruth_depth = std::move(depth); }

const KnotTrajectory& Reconstruction::trajectory() const { return state_->trajectory; }
std::vector<shared::GaussianParams> Reconstruction::gaussians() const { return state_->trainer.model().download(); }
SplatImages Reconstruction::render_at(double t) {
  return state_->trainer.render(state_->trajectory.pose_at(t), float(state_->config.render.background));
}
const std::vector<double>& Reconstruction::boundaries() const { return state_->boundaries; }
const std::vector<StageStatistics>& Reconstruction::stages() const { return state_->stages; }
const std::optional<SweepMotionResult>& Reconstruction::initial_motion() const { return state_->initial_motion; }
const std::vector<Reconstruction::WindowDepth>& Reconstruction::window_depths() const {
  return state_->window_depths;
}
const std::vector<Reconstruction::RollSweep>& Reconstruction::roll_sweeps() const { return state_->roll_sweeps; }
const std::vector<Reconstruction::Insertion>& Reconstruction::insertions() const { return state_->insertions; }
const std::vector<Reconstruction::TrackingError>& Reconstruction::oracle_tracking_errors() const {
  return state_->oracle_errors;
}
const std::vector<Reconstruction::TrackingError>& Reconstruction::retracking_errors() const {
  return state_->retrack_errors;
}
const std::vector<LossSample>& Reconstruction::losses() const { return state_->losses; }
uint32_t Reconstruction::total_iterations() const { return state_->iterations_done; }
uint64_t Reconstruction::events_used() const { return state_->events_used; }

}  // namespace e2egs::host::pipeline
