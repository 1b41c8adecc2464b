#pragma once
// Random scenes, gradients and statistics for the optimiser's tests.

#include "shaders/optim/optim_shared.h"

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace e2egs::testing {

inline float* floats(shared::GaussianParams& g) { return reinterpret_cast<float*>(&g); }
inline const float* floats(const shared::GaussianParams& g) { return reinterpret_cast<const float*>(&g); }

inline bool bit_equal(const shared::GaussianParams& a, const shared::GaussianParams& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Means in a few units, log-scales around `log_scale_centre` +- 2.5 (a decade either way),
// unnormalised rotations, opacities from ~0.001 to ~0.98, colours N(0, 1).
inline std::vector<shared::GaussianParams> random_gaussians(std::mt19937& rng, size_t n, double log_scale_centre = -4.0) {
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> ls(float(log_scale_centre) - 2.5f, float(log_scale_centre) + 2.5f);
  std::uniform_real_distribution<float> logit(-7.0f, 4.0f);
  std::vector<shared::GaussianParams> out(n);
  for (auto& g : out)
    g = {2 * normal(rng), 2 * normal(rng), 2 * normal(rng), ls(rng),    ls(rng),     ls(rng),
         normal(rng),     normal(rng),     normal(rng),     normal(rng), logit(rng), normal(rng)};
  return out;
}

// Gradient components of magnitude 1e-6 to 1 (log-uniform), random signs, ~5% exact zeros: the
// range where float32 Adam is well conditioned (squares stay normal floats).
inline std::vector<shared::GaussianParams> random_gradients(std::mt19937& rng, size_t n) {
  std::uniform_real_distribution<float> exponent(-6.0f, 0.0f), u(0.0f, 1.0f);
  std::vector<shared::GaussianParams> out(n);
  for (auto& g : out)
    for (int k = 0; k < 12; ++k) {
      const float r = u(rng);
      floats(g)[k] = r < 0.05f ? 0.0f : (r < 0.525f ? -1.0f : 1.0f) * std::pow(10.0f, exponent(rng));
    }
  return out;
}

}  // namespace e2egs::testing
