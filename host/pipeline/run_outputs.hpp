#pragma once
// What `e2egs run` leaves in its output folder (every file written atomically):
//   trajectory.txt   TUM, camera-to-world at the knot times (evo reads it)
//   gaussians.ply    3DGS layout (splat viewers open it)
//   config.toml      the configuration in use
//   renders/         the scene at the ground-truth frame times, with images.txt; with ground-truth
//                    depth frames also its expected depth there (depth_*.exr, depth.txt)
//   metrics.json     ATE (SE(3) and Sim(3)), PSNR / SSIM, the map's depth error, times, counts
//   report.html      trajectories, ATE over time, loss curves, renders beside frames
// (log.txt and dumps/ are written while it runs.)

#include "host/geometry/trajectory.hpp"
#include "host/pipeline/config.hpp"
#include "host/pipeline/reconstruction.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace e2egs::host::pipeline {

struct RunContext {
  std::string device;
  std::string data;
  std::optional<Trajectory> groundtruth;  // camera-to-world
  std::filesystem::path frame_list;        // images.txt of ground-truth frames; empty: none
  std::filesystem::path depth_list;        // depth.txt of ground-truth depth frames; empty: none
  double wall_seconds = 0.0;
  std::string status = "complete";         // "complete", "interrupted", "diverged: ..."
};

// Saves the state that is always worth keeping: trajectory, Gaussians, config.
void write_state(const std::filesystem::path& out, Reconstruction& reconstruction, const Config& config);

// Renders at the frame times, evaluates what ground truth allows, writes metrics.json and
// report.html. Returns the metrics as JSON text (also printed by the CLI).
std::string write_evaluation(const std::filesystem::path& out, Reconstruction& reconstruction, const Config& config,
                             const RunContext& context);

}  // namespace e2egs::host::pipeline
