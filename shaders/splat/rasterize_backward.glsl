// VJP of rasterize.comp, shared by the three accumulation variants (splat_backward_shared.h).
// The including file defines exactly one of SPLAT_ACCUMULATE_SLOTS, SPLAT_ACCUMULATE_ATOMIC,
// SPLAT_ACCUMULATE_CAS.
//
// Per pixel, walking back to front with S_I, S_D the contributions of everything behind entry k
// (the background included in S_I):
//   dI/dalpha_k = c_k T_k - S_I / (1 - alpha_k),  dD/dalpha_k = z_k T_k - S_D / (1 - alpha_k),
//   dA/dalpha_k = T_final / (1 - alpha_k),         dI/dc_k = dD/dz_k = alpha_k T_k,
// then alpha = opacity exp(power) (no gradient where alpha is clamped at 0.99) and
// power = -0.5 (a dx^2 + c dy^2) - b dx dy, d = pixel - mean.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#ifdef SPLAT_ACCUMULATE_ATOMIC
#extension GL_EXT_shader_atomic_float : require
#endif

#include "splat/splat_backward_shared.h"
#include "splat/tile.glsl"

// Subgroups per workgroup (invocations / subgroup size), sizing the partial sums in shared memory.
layout(constant_id = 0) const uint MAX_SUBGROUPS = 32;
// SPLAT_SUBGROUP_SUMS_*: the butterfly where the subgroup has at least 8 lanes, unless forced off.
layout(constant_id = 1) const uint SUBGROUP_SUMS = SPLAT_SUBGROUP_SUMS_BUTTERFLY;
// Pixels per invocation, and the invocations (TILE x TILE / PIXELS; the host sets both):
// invocation i is (x, y) = (i % TILE, i / TILE) and owns the tile's pixels (x, y + q ROWS), q < PIXELS.
// The workgroup is 1-D because drivers form subgroups along x: llvmpipe with 16 lanes runs each
// row of an 8-wide 2-D workgroup as a subgroup of 8 active lanes, which the sums cannot survive.
layout(constant_id = 2) const uint PIXELS = 1;
layout(constant_id = 3) const uint INVOCATIONS = SPLAT_TILE_DEFAULT * SPLAT_TILE_DEFAULT;
layout(local_size_x_id = 3) in;
const uint ROWS = INVOCATIONS / TILE;

layout(std430, binding = SPLAT_RBWD_BINDING_PROJECTED) readonly buffer Projected { ProjectedGaussian projected[]; };
layout(std430, binding = SPLAT_RBWD_BINDING_RANGES) readonly buffer Ranges { TileRange ranges[]; };
layout(std430, binding = SPLAT_RBWD_BINDING_ENTRY_IDS) readonly buffer EntryIds { uint entry_ids[]; };
layout(std430, binding = SPLAT_RBWD_BINDING_ENTRY_GAUSSIANS) readonly buffer EntryGaussians { uint entry_gaussians[]; };
layout(std430, binding = SPLAT_RBWD_BINDING_IMAGE) readonly buffer Image { float image[]; };
layout(std430, binding = SPLAT_RBWD_BINDING_PIXEL_GRADIENTS) readonly buffer PixelGradients { float pixel_gradients[]; };
#if defined(SPLAT_ACCUMULATE_CAS)
layout(std430, binding = SPLAT_RBWD_BINDING_GRADIENTS) buffer Gradients { uint gradient_bits[]; };
#else
layout(std430, binding = SPLAT_RBWD_BINDING_GRADIENTS) buffer Gradients { float gradients[]; };
#endif
layout(push_constant) uniform Push { SplatBackwardPush pc; };

shared vec4 s_mean_opacity_depth[TILE_PIXELS];
shared vec4 s_conic_intensity[TILE_PIXELS];
shared uint s_target[TILE_PIXELS];  // entry slot or Gaussian id, by variant
shared float s_partial[MAX_SUBGROUPS * SPLAT_BACKWARD_CHUNK * SPLAT_GRAD2D_FLOATS];
shared uint s_tile_last;

void store(uint target, uint component, float value) {
#if defined(SPLAT_ACCUMULATE_SLOTS)
  gradients[target * SPLAT_GRAD2D_FLOATS + component] = value;
#elif defined(SPLAT_ACCUMULATE_ATOMIC)
  if (value != 0.0) atomicAdd(gradients[target * SPLAT_GRAD2D_FLOATS + component], value);
#else
  if (value == 0.0) return;
  const uint index = target * SPLAT_GRAD2D_FLOATS + component;
  uint expected = gradient_bits[index];
  while (true) {
    const uint seen = atomicCompSwap(gradient_bits[index], expected, floatBitsToUint(uintBitsToFloat(expected) + value));
    if (seen == expected) break;
    expected = seen;
  }
#endif
}

// The subgroup's sums of the 8 gradient components at once, lane c (c < 8) receiving component c:
// a butterfly over lane bits 4, 2, 1 in which each lane keeps the half of its values whose
// component index matches its own bit and hands the other half to its partner (7 shuffles for the
// 8 sums, where 8 separate reductions take 8 log2(size)), then plain butterflies over the higher
// lane bits. The order of additions is fixed: the result does not depend on scheduling.
float subgroup_transpose_sum(float v[SPLAT_GRAD2D_FLOATS]) {
  const uint lane = gl_SubgroupInvocationID;
  float half_sums[4], quarter_sums[2];
  const bool high4 = (lane & 4u) != 0u, high2 = (lane & 2u) != 0u, high1 = (lane & 1u) != 0u;
  for (uint c = 0; c < 4; ++c)
    half_sums[c] = (high4 ? v[c + 4] : v[c]) + subgroupShuffleXor(high4 ? v[c] : v[c + 4], 4u);
  for (uint c = 0; c < 2; ++c)
    quarter_sums[c] = (high2 ? half_sums[c + 2] : half_sums[c]) +
                      subgroupShuffleXor(high2 ? half_sums[c] : half_sums[c + 2], 2u);
  float sum = (high1 ? quarter_sums[1] : quarter_sums[0]) + subgroupShuffleXor(high1 ? quarter_sums[0] : quarter_sums[1], 1u);
  for (uint stride = 8u; stride < gl_SubgroupSize; stride *= 2u) sum += subgroupShuffleXor(sum, stride);
  return sum;
}

// The subgroup's sums of one entry's gradient components: each lane that ends with component c's
// sum hands it to `deliver` (a store into the entry's target when the workgroup is one subgroup,
// else a partial for the fixed-order sum over subgroups).
#define SUBGROUP_COMPONENT_SUMS(grad, deliver)                                                \
  if (SUBGROUP_SUMS == SPLAT_SUBGROUP_SUMS_BUTTERFLY && gl_SubgroupSize >= SPLAT_GRAD2D_FLOATS) { \
    const float sum = subgroup_transpose_sum(grad);                                           \
    if (gl_SubgroupInvocationID < SPLAT_GRAD2D_FLOATS) deliver(gl_SubgroupInvocationID, sum);  \
  } else {                                                                                    \
    for (uint c = 0; c < SPLAT_GRAD2D_FLOATS; ++c) {                                          \
      const float sum = subgroupAdd(grad[c]);                                                 \
      if (subgroupElect()) deliver(c, sum);                                                   \
    }                                                                                         \
  }

// One pixel's state while the tile's entries are walked back to front.
struct PixelState {
  vec2 p;
  float T, S_I, S_D, T_final, g_intensity, g_alpha, g_depth;
  uint last;
};

PixelState load_pixel(uvec2 pixel, uint range_begin) {
  PixelState s;
  s.p = vec2(pixel);
  s.T = 1.0, s.g_intensity = 0.0, s.g_alpha = 0.0, s.g_depth = 0.0;
  s.last = range_begin;
  if (pixel.x < pc.camera.width && pixel.y < pc.camera.height) {
    const uint pixels = pc.camera.image_plane_stride, index = pixel.y * pc.camera.width + pixel.x;
    s.T = image[SPLAT_IMAGE_TRANSMITTANCE * pixels + index];
    s.last = floatBitsToUint(image[SPLAT_IMAGE_LAST * pixels + index]);
    s.g_intensity = pixel_gradients[index];
    if ((pc.pixel_gradient_planes & SPLAT_PIXEL_GRADIENT_ALPHA) != 0u) s.g_alpha = pixel_gradients[pixels + index];
    if ((pc.pixel_gradient_planes & SPLAT_PIXEL_GRADIENT_DEPTH) != 0u) s.g_depth = pixel_gradients[2u * pixels + index];
  }
  s.T_final = s.T;
  s.S_I = s.T_final * pc.camera.background, s.S_D = 0.0;
  return s;
}

// Adds the pixel's share of staged entry n (the k-th of the tile's list) to grad and steps the
// pixel's state past it.
void accumulate(inout PixelState s, uint n, uint k, inout float grad[SPLAT_GRAD2D_FLOATS]) {
  if (k >= s.last) return;
  const vec4 mod = s_mean_opacity_depth[n];
  const vec4 ci = s_conic_intensity[n];
  const vec2 d = s.p - mod.xy;
  const float power = -0.5 * (ci.x * d.x * d.x + ci.z * d.y * d.y) - ci.y * d.x * d.y;
  const float falloff = exp(power);
  const float raw_alpha = mod.z * falloff;
  const float alpha = min(float(SPLAT_MAX_ALPHA), raw_alpha);
  if (power > 0.0 || alpha < float(SPLAT_MIN_ALPHA)) return;
  const float inv_keep = 1.0 / (1.0 - alpha);
  const float T_k = s.T * inv_keep;
  const float weight = alpha * T_k;
  grad[SPLAT_GRAD2D_INTENSITY] += s.g_intensity * weight;
  grad[SPLAT_GRAD2D_DEPTH] += s.g_depth * weight;
  const float dL_dalpha =
      (s.g_intensity * (ci.w * s.T - s.S_I) + s.g_depth * (mod.w * s.T - s.S_D) + s.g_alpha * s.T_final) * inv_keep;
  s.S_I += ci.w * weight;
  s.S_D += mod.w * weight;
  s.T = T_k;
  if (raw_alpha < float(SPLAT_MAX_ALPHA)) {
    grad[SPLAT_GRAD2D_OPACITY] += dL_dalpha * falloff;
    const float dL_dpower = dL_dalpha * raw_alpha;
    grad[SPLAT_GRAD2D_MEAN_X] += dL_dpower * (ci.x * d.x + ci.y * d.y);
    grad[SPLAT_GRAD2D_MEAN_Y] += dL_dpower * (ci.y * d.x + ci.z * d.y);
    grad[SPLAT_GRAD2D_CONIC_A] += -0.5 * dL_dpower * d.x * d.x;
    grad[SPLAT_GRAD2D_CONIC_B] += -dL_dpower * d.x * d.y;
    grad[SPLAT_GRAD2D_CONIC_C] += -0.5 * dL_dpower * d.y * d.y;
  }
}

void main() {
  const uvec2 local = uvec2(gl_LocalInvocationIndex % TILE, gl_LocalInvocationIndex / TILE);
  const uvec2 first_pixel = gl_WorkGroupID.xy * TILE + local;
  const uint tile = gl_WorkGroupID.y * pc.camera.tiles_x + gl_WorkGroupID.x;
  const TileRange range = ranges[tile];
  PixelState px[PIXELS];
  for (uint q = 0; q < PIXELS; ++q) px[q] = load_pixel(first_pixel + uvec2(0, q * ROWS), range.begin);

  if (gl_LocalInvocationIndex == 0) s_tile_last = range.begin;
  barrier();
  for (uint q = 0; q < PIXELS; ++q) atomicMax(s_tile_last, px[q].last);
  barrier();
  const uint tile_last = s_tile_last;

  for (uint end = tile_last; end > range.begin;) {
    const uint batch = min(TILE_PIXELS, end - range.begin);
    barrier();  // the previous batch's reads are done
    for (uint slot = gl_LocalInvocationIndex; slot < batch; slot += INVOCATIONS) {
      const uint k = end - 1u - slot;  // slot 0 holds the backmost entry
      const uint entry = entry_ids[k];
      const uint id = entry_gaussians[entry];
      const ProjectedGaussian g = projected[id];
      s_mean_opacity_depth[slot] = vec4(g.mean_x, g.mean_y, g.opacity, g.depth);
      s_conic_intensity[slot] = vec4(g.conic_a, g.conic_b, g.conic_c, g.intensity);
#if defined(SPLAT_ACCUMULATE_SLOTS)
      s_target[slot] = entry;
#else
      s_target[slot] = id;
#endif
    }
    barrier();

    // A workgroup of one subgroup (a CPU device's column per invocation) stores each entry's sums
    // from the lanes that hold them, with neither the partials nor their barriers; 0.0 + sum is
    // what the fixed-order sum below gives for one subgroup, so the two paths agree to the bit.
    if (MAX_SUBGROUPS == 1 && gl_NumSubgroups == 1) {
      for (uint n = 0; n < batch; ++n) {
        float grad[SPLAT_GRAD2D_FLOATS] = float[](0, 0, 0, 0, 0, 0, 0, 0);
        for (uint q = 0; q < PIXELS; ++q) accumulate(px[q], n, end - 1u - n, grad);
#define STORE_SUM(c, sum) store(s_target[n], c, 0.0 + sum)
        SUBGROUP_COMPONENT_SUMS(grad, STORE_SUM)
#undef STORE_SUM
      }
      end -= batch;
      continue;
    }
    for (uint chunk = 0; chunk < batch; chunk += SPLAT_BACKWARD_CHUNK) {
      for (uint j = 0; j < SPLAT_BACKWARD_CHUNK; ++j) {  // uniform: every invocation reaches the sums
        const uint n = chunk + j;
        float grad[SPLAT_GRAD2D_FLOATS] = float[](0, 0, 0, 0, 0, 0, 0, 0);
        if (n < batch)
          for (uint q = 0; q < PIXELS; ++q) accumulate(px[q], n, end - 1u - n, grad);
        const uint partial = (gl_SubgroupID * SPLAT_BACKWARD_CHUNK + j) * SPLAT_GRAD2D_FLOATS;
#define KEEP_PARTIAL(c, sum) s_partial[partial + (c)] = sum
        SUBGROUP_COMPONENT_SUMS(grad, KEEP_PARTIAL)
#undef KEEP_PARTIAL
      }
      barrier();
      // Fixed-order sum over subgroups: the result does not depend on scheduling.
      for (uint slot = gl_LocalInvocationIndex; slot < SPLAT_BACKWARD_CHUNK * SPLAT_GRAD2D_FLOATS; slot += INVOCATIONS) {
        const uint j = slot / SPLAT_GRAD2D_FLOATS, c = slot % SPLAT_GRAD2D_FLOATS;
        if (chunk + j < batch) {
          float sum = 0.0;
          for (uint s = 0; s < gl_NumSubgroups; ++s) sum += s_partial[s * SPLAT_BACKWARD_CHUNK * SPLAT_GRAD2D_FLOATS + slot];
          store(s_target[chunk + j], c, sum);
        }
      }
      barrier();
    }
    end -= batch;
  }
}
