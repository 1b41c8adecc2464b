#pragma once
// The pose-free reconstruction (issue 6, FACTS section 2): from an event stream and intrinsics,
// a camera trajectory (one knot per chunk boundary) and a Gaussian scene.
//
//   init      the first init.chunks chunks: knots at identity, Gaussians edge-guided (on the first
//             chunk's edge map) or in IncEventGS's random cube; Gaussians and knots 1..n jointly
//             (knot 0 stays the identity: it fixes the gauge)
//   tracking  each later chunk: a new end knot seeded at constant velocity, optimised alone
//   mapping   every mapping.every chunks: new Gaussians where the newest chunk's view is empty,
//             then Gaussians and the knots of the last window_chunks chunks
//   global    every global_every chunks all chunks, and a final global adjustment at the end
// Every iteration draws window.per_iteration event windows over the stage's span; the loss is the
// edge-weighted E2EGS loss (loss.edge) against each window's chunk edge map.

#include "engine/context.hpp"
#include "engine/pipeline.hpp"
#include "engine/profiler.hpp"
#include "host/events/event_stream.hpp"
#include "host/geometry/knot_trajectory.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/gpu/splat_renderer.hpp"
#include "host/pipeline/config.hpp"
#include "host/pipeline/scene_init.hpp"
#include "host/pipeline/sweep_motion.hpp"

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace e2egs::host::pipeline {

struct StageStatistics {
  std::string name;  // "init", "tracking", "mapping", "global", "final"
  uint32_t runs = 0, iterations = 0;
  double seconds = 0.0;
  uint64_t windows = 0, longest_window_events = 0;  // event windows drawn, and the most events one held
};

// One point of a loss curve.
struct LossSample {
  std::string stage;
  uint32_t iteration = 0;  // over the whole run
  double loss = 0.0;
};

struct Progress {
  std::string stage;
  size_t chunk = 0, chunks = 0;
  uint32_t iteration = 0, iterations = 0;  // within the stage
  double loss = 0.0;
  // Events accumulated into windows per wall second, and the time left from the schedule at the
  // mean time an iteration has taken, both since the run's first iteration; 0 and -1 (unknown)
  // until a second one has run.
  double events_per_second = 0.0;
  double eta_seconds = -1.0;
  uint32_t gaussians = 0;
};

// Thrown when the loss or a gradient stops being finite; the reconstruction then holds the last
// good state (trajectory and Gaussians) for the caller to save.
class DivergenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};

class Reconstruction {
 public:
  // `events` must outlive the reconstruction; the ground truth (camera-to-world, may be absent)
  // places the chunks when chunk.duration is 0, and gives the initial knots only when the
  // diagnostic init.groundtruth_poses asks for them.
  Reconstruction(const engine::Context& context, engine::PipelineCache& cache, const Config& config,
                 const EventStream& events, const PinholeCamera& camera, const std::optional<Trajectory>& groundtruth);
  ~Reconstruction();

  // Runs every stage. `interrupted` is polled every iteration (when it returns true Interrupted
  // is thrown and the state kept); `progress` is called every few iterations and at stage ends; `warn` for recoverable
  // problems (empty chunks, chunks without edges).
  void run(const std::function<bool()>& interrupted, const std::function<void(const Progress&)>& progress,
           const std::function<void(const std::string&)>& warn);
  // With run.dump_every > 0: every that many iterations, images of the iteration's last window
  // go to this folder (created on first use): iter_NNNNNN_{render,events,synthesised,edges,error}.png.
  void set_dump_folder(const std::filesystem::path& folder);
  // GPU time of every pass of the stages' iterations (event maps, edge maps, splatting and its
  // VJP, loss, optimiser, densification) goes to `profiler` (not owned; nullptr: none).
  void set_profiler(engine::Profiler* profiler);
  // The ground-truth depth of the first view, used only when the diagnostic init.groundtruth_depth
  // asks for it (before run()).
  void set_groundtruth_depth(DepthImage depth);

  // The current (or, after a DivergenceError, the last good) state.
  const KnotTrajectory& trajectory() const;
  std::vector<shared::GaussianParams> gaussians() const;
  // Renders the current scene at time t of the trajectory.
  SplatImages render_at(double t);
  const std::vector<double>& boundaries() const;
  const std::vector<StageStatistics>& stages() const;
  // What init.motion = "sweep" found (after run() has started), or nothing.
  const std::optional<SweepMotionResult>& initial_motion() const;
  // One entry per space sweep of mapping.event_depth_chunks, in the order they ran.
  struct WindowDepth {
    size_t last_chunk = 0;
    double t0 = 0.0, t1 = 0.0;  // the swept events' span
    size_t pixels_kept = 0;     // of the reference view, with a depth
    size_t moved = 0;           // Gaussians slid to it
  };
  const std::vector<WindowDepth>& window_depths() const;
  // One entry per roll sweep of mapping.roll_sweep_degrees, in the order they ran.
  struct RollSweep {
    size_t last_chunk = 0;
    double t0 = 0.0, t1 = 0.0;      // the window's span
    double rate = 0.0;              // radians per second applied to the window's knots (0: none)
    double focus_before = 0.0, focus = 0.0;
  };
  const std::vector<RollSweep>& roll_sweeps() const;
  // One entry per insertion of mapping.new_gaussians (before each local bundle adjustment).
  struct Insertion {
    size_t chunk = 0;
    uint32_t room = 0;        // free slots of the model (mapping.max_gaussians or densify.max_gaussians)
    uint32_t candidates = 0;  // pixels whose rendered alpha is below mapping.new_alpha_threshold
    uint32_t added = 0;
  };
  const std::vector<Insertion>& insertions() const;
  // The diagnostics tracking.groundtruth_oracle and tracking.retrack_final: per tracked chunk, the
  // errors of the tracked knot and of its constant-velocity seed against the ground truth's knot,
  // Log(T T_true^-1) in the camera frame ([rho; theta], scene units and radians), and the true
  // motion of the chunk, Log(T_true(k) T(k-1)^-1), where knot k - 1 is the truth's.
  struct TrackingError {
    size_t chunk = 0;
    Vector6d tracked = Vector6d::Zero(), seed = Vector6d::Zero(), motion = Vector6d::Zero();
  };
  const std::vector<TrackingError>& oracle_tracking_errors() const;  // during the run, on the map so far
  const std::vector<TrackingError>& retracking_errors() const;       // after it, on the final map
  const std::vector<LossSample>& losses() const;
  uint32_t total_iterations() const;
  uint64_t events_used() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace e2egs::host::pipeline
