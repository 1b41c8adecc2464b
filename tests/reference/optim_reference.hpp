#pragma once
// CPU oracle of the Gaussian optimiser (shaders/optim/, host/gpu/gaussian_optimizer.hpp and
// gaussian_densifier.hpp): Adam in double precision, densification statistics, and densify +
// prune written from the documented rules, one Gaussian at a time, with no scan and no
// compaction tricks. Its densify decisions use the same float32 thresholds as the host (the
// documented contract), so they must match the GPU exactly; split children are sampled in
// double from the same counter-based random numbers (optim_shared.h) and match to rounding.

#include "host/gpu/gaussian_densifier.hpp"
#include "host/gpu/gaussian_optimizer.hpp"
#include "shaders/optim/optim_shared.h"

#include <array>
#include <cstdint>
#include <vector>

namespace e2egs::reference {

using Params12 = std::array<double, 12>;  // a GaussianParams' floats in struct order

Params12 to_double(const shared::GaussianParams& g);
shared::GaussianParams to_float(const Params12& p);

// Parameter group of float k of a GaussianParams: 0 means, 1 log-scales, 2 rotation,
// 3 opacity, 4 f_dc.
int parameter_group(int k);

struct AdamState {
  std::vector<Params12> params, first, second;
};
AdamState adam_initial_state(const std::vector<shared::GaussianParams>& params);

// One Adam step (torch.optim.Adam), skipping Gaussians whose gradient has a non-finite component.
void adam_step(AdamState& state, const std::vector<shared::GaussianParams>& gradients,
               const host::AdamSettings& settings, uint32_t step);

// DensityStats::record on the host.
void accumulate_stats(std::vector<shared::GaussianStats>& stats, const std::vector<shared::ProjectedGaussian>& projected,
                      const std::vector<float>& mean2d_gradient, host::ScreenGradientScale scale);

enum class Origin { Kept, Cloned, Child };

struct DensifyOutput {
  std::vector<shared::GaussianParams> params, first, second;
  std::vector<uint32_t> source;  // per output: the source index
  std::vector<Origin> origin;    // per output: a surviving source, a clone, a split child
  host::DensifyResult result;
};

DensifyOutput densify(const std::vector<shared::GaussianParams>& params, const std::vector<shared::GaussianParams>& first,
                      const std::vector<shared::GaussianParams>& second, const std::vector<shared::GaussianStats>& stats,
                      const host::DensifySettings& settings, uint32_t capacity, uint32_t step, uint64_t seed);

// Normal draws z of split child `child` of Gaussian `index` (Box-Muller in double).
std::array<double, 3> split_normals(uint64_t seed, uint32_t step, uint32_t index, uint32_t child);

}  // namespace e2egs::reference
