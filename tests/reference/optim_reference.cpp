#include "tests/reference/optim_reference.hpp"

#include "tests/reference/splat_reference.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace e2egs::reference {

Params12 to_double(const shared::GaussianParams& g) {
  float f[12];
  std::memcpy(f, &g, sizeof f);
  Params12 p;
  for (int k = 0; k < 12; ++k) p[k] = f[k];
  return p;
}

shared::GaussianParams to_float(const Params12& p) {
  float f[12];
  for (int k = 0; k < 12; ++k) f[k] = static_cast<float>(p[k]);
  shared::GaussianParams g;
  std::memcpy(&g, f, sizeof g);
  return g;
}

int parameter_group(int k) {
  if (k < 3) return 0;
  if (k < 6) return 1;
  if (k < 10) return 2;
  return k == 10 ? 3 : 4;
}

AdamState adam_initial_state(const std::vector<shared::GaussianParams>& params) {
  AdamState s;
  for (const auto& g : params) {
    s.params.push_back(to_double(g));
    s.first.push_back(Params12{});
    s.second.push_back(Params12{});
  }
  return s;
}

void adam_step(AdamState& state, const std::vector<shared::GaussianParams>& gradients, const host::AdamSettings& a,
               uint32_t step) {
  const double rates[5] = {a.lr_means, a.lr_log_scales, a.lr_rotation, a.lr_opacity, a.lr_f_dc};
  const double b1 = a.beta1, b2 = a.beta2, eps = a.epsilon;
  const double bc1 = 1.0 - std::pow(b1, step), bc2 = 1.0 - std::pow(b2, step);
  for (size_t i = 0; i < state.params.size(); ++i) {
    const Params12 g = to_double(gradients[i]);
    bool finite = true;
    for (double x : g) finite = finite && std::isfinite(x);
    if (!finite) continue;
    Params12 pulled = g;
    if (a.opacity_decay != 0.0f) {
      const double opacity = 1.0 / (1.0 + std::exp(-state.params[i][10]));
      pulled[10] += double(a.opacity_decay) * opacity * (1.0 - opacity);
    }
    for (int k = 0; k < 12; ++k) {
      double& m = state.first[i][k];
      double& v = state.second[i][k];
      m = b1 * m + (1.0 - b1) * pulled[k];
      v = b2 * v + (1.0 - b2) * pulled[k] * pulled[k];
      state.params[i][k] -= rates[parameter_group(k)] * (m / bc1) / (std::sqrt(v / bc2) + eps);
    }
  }
}

void accumulate_stats(std::vector<shared::GaussianStats>& stats, const std::vector<shared::ProjectedGaussian>& projected,
                      const std::vector<float>& mean2d_gradient, host::ScreenGradientScale scale) {
  for (size_t i = 0; i < stats.size(); ++i) {
    if (projected[i].radius == 0) continue;
    const double gx = double(mean2d_gradient[2 * i]) * scale.x, gy = double(mean2d_gradient[2 * i + 1]) * scale.y;
    if (!std::isfinite(gx) || !std::isfinite(gy)) continue;
    stats[i].gradient_norm_sum = static_cast<float>(stats[i].gradient_norm_sum + std::hypot(gx, gy));
    stats[i].visible_count += 1;
    stats[i].max_radius = std::max(stats[i].max_radius, projected[i].radius);
  }
}

std::array<double, 3> split_normals(uint64_t seed, uint32_t step, uint32_t index, uint32_t child) {
  const uint32_t key = shared::optim_random_key(uint32_t(seed), uint32_t(seed >> 32), step, index);
  double z[4];
  for (uint32_t pair = 0; pair < 2; ++pair) {
    const uint32_t draw = child * OPTIM_NORMALS_PER_CHILD + 2 * pair;
    const double u1 = shared::optim_uniform(shared::optim_random_bits(key, draw));
    const double u2 = shared::optim_uniform(shared::optim_random_bits(key, draw + 1));
    const double r = std::sqrt(-2.0 * std::log(u1)), angle = 2.0 * std::numbers::pi * u2 - std::numbers::pi;
    z[2 * pair] = r * std::cos(angle);
    z[2 * pair + 1] = r * std::sin(angle);
  }
  return {z[0], z[1], z[2]};
}

namespace {
enum class Want { Prune, Keep, Clone, Split };

// The thresholds exactly as the host hands them to the kernels (float32).
struct Limits {
  float opacity_logit, clone_log_scale, world_log_scale;
};

Limits limits(const host::DensifySettings& s) {
  const double o = s.min_opacity, extent = s.scene_extent;
  Limits l;
  l.opacity_logit = o > 0 ? float(std::log(o / (1 - o))) : -std::numeric_limits<float>::infinity();
  l.clone_log_scale = float(std::log(double(s.percent_dense) * extent));
  l.world_log_scale = std::isinf(s.max_world_scale_fraction) ? std::numeric_limits<float>::infinity()
                                                             : float(std::log(double(s.max_world_scale_fraction) * extent));
  return l;
}

Want wanted(const shared::GaussianParams& g, const shared::GaussianStats& st, const host::DensifySettings& s,
            const Limits& l) {
  for (double x : to_double(g))
    if (!std::isfinite(x)) return Want::Prune;
  const float max_log_scale = std::max({g.log_scale_x, g.log_scale_y, g.log_scale_z});
  if (g.opacity_logit < l.opacity_logit) return Want::Prune;
  if (max_log_scale > l.world_log_scale) return Want::Prune;
  if (s.max_screen_radius > 0 && st.max_radius > s.max_screen_radius) return Want::Prune;
  const float bar = s.gradient_threshold * float(st.visible_count);  // float32 product, as documented
  if (st.visible_count == 0 || !(st.gradient_norm_sum >= bar)) return Want::Keep;
  return max_log_scale <= l.clone_log_scale ? Want::Clone : Want::Split;
}

shared::GaussianParams child_of(const shared::GaussianParams& g, const std::array<double, 3>& z) {
  const Eigen::Vector4d q(g.rot_w, g.rot_x, g.rot_y, g.rot_z);
  const Eigen::Matrix3d R = q.norm() > 0 ? rotation_from_quaternion_wxyz(q) : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d scaled(std::exp(double(g.log_scale_x)) * z[0], std::exp(double(g.log_scale_y)) * z[1],
                               std::exp(double(g.log_scale_z)) * z[2]);
  const Eigen::Vector3d mean = Eigen::Vector3d(g.mean_x, g.mean_y, g.mean_z) + R * scaled;
  const float shrink = float(std::log(1.6));
  shared::GaussianParams c = g;
  c.mean_x = float(mean.x());
  c.mean_y = float(mean.y());
  c.mean_z = float(mean.z());
  c.log_scale_x = g.log_scale_x - shrink;
  c.log_scale_y = g.log_scale_y - shrink;
  c.log_scale_z = g.log_scale_z - shrink;
  return c;
}
}  // namespace

DensifyOutput densify(const std::vector<shared::GaussianParams>& params, const std::vector<shared::GaussianParams>& first,
                      const std::vector<shared::GaussianParams>& second, const std::vector<shared::GaussianStats>& stats,
                      const host::DensifySettings& settings, uint32_t capacity, uint32_t step, uint64_t seed) {
  const Limits l = limits(settings);
  const size_t n = params.size();
  std::vector<Want> want(n);
  size_t survivors = 0;
  for (size_t i = 0; i < n; ++i) {
    want[i] = wanted(params[i], stats[i], settings, l);
    if (want[i] != Want::Prune) ++survivors;
  }
  size_t free_slots = capacity - survivors;
  DensifyOutput out;
  const shared::GaussianParams zero{};
  auto emit = [&](const shared::GaussianParams& p, const shared::GaussianParams& m, const shared::GaussianParams& v,
                  uint32_t source, Origin origin) {
    out.params.push_back(p);
    out.first.push_back(m);
    out.second.push_back(v);
    out.source.push_back(source);
    out.origin.push_back(origin);
  };
  for (uint32_t i = 0; i < n; ++i) {
    Want w = want[i];
    if (w == Want::Clone || w == Want::Split) {
      if (free_slots == 0) {
        w = Want::Keep;
        ++out.result.denied;
      } else {
        --free_slots;
      }
    }
    switch (w) {
      case Want::Prune:
        ++out.result.pruned;
        break;
      case Want::Keep:
        emit(params[i], first[i], second[i], i, Origin::Kept);
        break;
      case Want::Clone:
        emit(params[i], first[i], second[i], i, Origin::Kept);
        emit(params[i], zero, zero, i, Origin::Cloned);
        ++out.result.cloned;
        break;
      case Want::Split:
        for (uint32_t child = 0; child < 2; ++child)
          emit(child_of(params[i], split_normals(seed, step, i, child)), zero, zero, i, Origin::Child);
        ++out.result.split;
        break;
    }
  }
  out.result.count = static_cast<uint32_t>(out.params.size());
  return out;
}

}  // namespace e2egs::reference
