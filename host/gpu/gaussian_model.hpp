#pragma once
// The Gaussian scene on the device, as the optimiser sees it: parameters, their gradients and
// both Adam moments (all GaussianParams-shaped, index-aligned), and densification statistics,
// sized for `capacity` Gaussians of which the first count() are live. Parameters and moments are
// double-buffered: densify compacts into the spare set and swaps (host/gpu/gaussian_densifier.hpp).
// The count lives on the host; only densify changes it, reading back one small result.

#include "engine/buffer.hpp"
#include "engine/commands.hpp"
#include "shaders/optim/optim_shared.h"

#include <cstdint>
#include <span>
#include <vector>

namespace e2egs::host {

class GaussianModel {
 public:
  GaussianModel(const engine::Context& context, uint32_t capacity);

  uint32_t capacity() const noexcept { return capacity_; }
  uint32_t count() const noexcept { return count_; }

  // Replaces the scene: count = params.size(); moments, gradients and statistics zeroed.
  void upload(std::span<const shared::GaussianParams> params);
  // Adds Gaussians after the live ones (count grows by params.size()) with zero moments, gradients
  // and statistics; the live ones and their Adam state stay on the device untouched.
  void append(std::span<const shared::GaussianParams> params);
  // Restores Adam state (e.g. a checkpoint); each must hold count() entries.
  void upload_moments(std::span<const shared::GaussianParams> first, std::span<const shared::GaussianParams> second);
  void upload_gradients(std::span<const shared::GaussianParams> gradients);
  void upload_stats(std::span<const shared::GaussianStats> stats);

  std::vector<shared::GaussianParams> download() const;
  std::vector<shared::GaussianParams> download_gradients() const;
  std::vector<shared::GaussianParams> download_first_moments() const;
  std::vector<shared::GaussianParams> download_second_moments() const;
  std::vector<shared::GaussianStats> download_stats() const;

  // Zeroes the live gradients, for a backward pass that accumulates into them.
  void record_clear_gradients(engine::CommandBatch& batch) const;

  // Device buffers of the live set, capacity() entries each (bind these to kernels).
  const engine::Buffer& params() const noexcept { return params_[live_]; }
  const engine::Buffer& gradients() const noexcept { return gradients_; }
  const engine::Buffer& first_moments() const noexcept { return first_moments_[live_]; }
  const engine::Buffer& second_moments() const noexcept { return second_moments_[live_]; }
  const engine::Buffer& stats() const noexcept { return stats_; }

  // The spare set densify writes next; exposed for tests that pre-fill outputs with garbage.
  const engine::Buffer& spare_params() const noexcept { return params_[1 - live_]; }
  const engine::Buffer& spare_first_moments() const noexcept { return first_moments_[1 - live_]; }
  const engine::Buffer& spare_second_moments() const noexcept { return second_moments_[1 - live_]; }

  const engine::Context& context() const noexcept { return context_; }

 private:
  friend class Densifier;
  // After densify wrote `count` Gaussians into the spare set.
  void swap_in_spare(uint32_t count) noexcept;
  void check_count(size_t entries, const char* what) const;

  const engine::Context& context_;
  uint32_t capacity_;
  uint32_t count_ = 0;
  int live_ = 0;
  engine::Buffer params_[2], first_moments_[2], second_moments_[2];
  engine::Buffer gradients_, stats_;
};

}  // namespace e2egs::host
