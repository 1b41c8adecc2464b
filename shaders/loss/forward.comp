#version 460
// One tile of the loss forward pass (loss_shared.h). E_hat is recomputed on the 5 px halo (2.6x
// the tile's logs) rather than read from an earlier pass, which would cost another dispatch,
// barrier and round trip of a plane through memory. Pixels outside the image enter the blurs as
// zeros.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "loss/loss_shared.h"
#include "loss/loss_common.glsl"

#define R LOSS_SSIM_RADIUS
#define SPAN (LOSS_TILE + 2 * R)
#define WINDOW (LOSS_BLOCK + 2 * R)  // inputs one item reads for LOSS_BLOCK outputs
#define STRIPS (LOSS_TILE / LOSS_BLOCK)

layout(local_size_x = LOSS_WORKGROUP_SIZE) in;
layout(std430, binding = LOSS_FORWARD_BINDING_INTENSITY0) readonly buffer Intensity0 { float intensity0[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_INTENSITY1) readonly buffer Intensity1 { float intensity1[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_ALPHA0) readonly buffer Alpha0 { float alpha0[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_ALPHA1) readonly buffer Alpha1 { float alpha1[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_EVENTS) readonly buffer Events { float events[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_EDGES) readonly buffer Edges { float edges[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_PIXELS) writeonly buffer Pixels { vec2 pixels[]; };
layout(std430, binding = LOSS_FORWARD_BINDING_TERMS) writeonly buffer Terms { vec4 terms[]; };
layout(push_constant) uniform Push { LossForwardPush pc; };

// Packed, and each blur item computes LOSS_BLOCK outputs from registers (see loss_shared.h).
shared vec2 s_ab[SPAN * SPAN];             // (E, E_hat), zero outside the image
shared vec4 s_rows[SPAN * LOSS_TILE];      // horizontal blurs of (a, b, a^2, b^2)
shared float s_rows_ab[SPAN * LOSS_TILE];  // and of ab
shared float s_edge[LOSS_MAX_SUBGROUPS];   // per subgroup
shared float s_dssim[LOSS_MAX_SUBGROUPS];
shared uint s_pixels[LOSS_MAX_SUBGROUPS];
#if SPAN * STRIPS > LOSS_WORKGROUP_SIZE || LOSS_TILE * STRIPS > LOSS_WORKGROUP_SIZE
#error "a blur pass has more items than the workgroup has threads"
#endif
#if SPAN * SPAN * 8 + SPAN * LOSS_TILE * 20 + LOSS_MAX_SUBGROUPS * 12 > LOSS_MAX_SHARED_BYTES
#error "forward tiles exceed the shared memory every Vulkan device has"
#endif

float events_hat(uint p) {
  return log_intensity(intensity1[pc.intensity1 + p], pc.transform) -
         log_intensity(intensity0[pc.intensity0 + p], pc.transform);
}

bool counted(ivec2 q, uint p) {
  const int b = int(pc.border);
  if (q.x < b || q.y < b || q.x >= int(pc.width) - b || q.y >= int(pc.height) - b) return false;
  if (pc.alpha_threshold > 0.0)
    return alpha0[pc.alpha0 + p] > pc.alpha_threshold && alpha1[pc.alpha1 + p] > pc.alpha_threshold;
  return true;
}

// SSIM, its partials and the L2 term at one pixel from its blurred statistics; adds the pixel's
// loss terms to the sums.
void pixel(ivec2 q, vec4 blurred, float blurred_ab, vec2 centre, inout float edge_sum, inout float dssim_sum,
           inout uint pixel_sum) {
  const float mu_a = blurred.x, mu_b = blurred.y, saa = blurred.z, sbb = blurred.w, sab = blurred_ab;
  const float a = centre.x, b = centre.y;
  const uint p = uint(q.y) * pc.width + uint(q.x);
  const bool keep = counted(q, p);
  const float m = keep ? 1.0 : 0.0;

  const float a1 = 2.0 * mu_a * mu_b + float(LOSS_SSIM_C1);
  const float a2 = 2.0 * (sab - mu_a * mu_b) + float(LOSS_SSIM_C2);
  const float b1 = mu_a * mu_a + mu_b * mu_b + float(LOSS_SSIM_C1);
  const float b2 = (saa - mu_a * mu_a) + (sbb - mu_b * mu_b) + float(LOSS_SSIM_C2);
  const float denominator = b1 * b2;
  const float ssim = (a1 * a2) / denominator;
  const float ds_dmu = (2.0 * mu_a * a2 - 2.0 * mu_a * a1) / denominator - ssim * (2.0 * mu_b / b1 - 2.0 * mu_b / b2);
  const float ds_dsbb = -ssim / b2;
  const float ds_dsab = 2.0 * a1 / denominator;

  // Selects, not products with m, keep a masked pixel's NaN out of the L2 terms; the SSIM
  // partials are products, as in the oracle, so a NaN there reaches the neighbours' gradients.
  // The blurred L2 term reads the same blurred means as SSIM (mu_b - mu_a = G*(E_hat - E)); it is
  // skipped outright at gamma = 0 so that a NaN within 5 px of a counted pixel leaves L_edge finite.
  const float weight = pc.beta == 0.0 ? 1.0 : 1.0 + pc.beta * edges[pc.edges + p];
  const float diff = b - a;
  const float sharp = 1.0 - pc.blur_share;
  float edge = weight * diff * diff * sharp;
  float d_blurred = 0.0;
  if (pc.blur_share > 0.0) {
    const float blurred_diff = mu_b - mu_a;
    edge += pc.blur_share * pc.blur_gain * weight * blurred_diff * blurred_diff;
    d_blurred = keep ? 2.0 * pc.blur_share * pc.blur_gain * weight * blurred_diff : 0.0;
  }
  edge_sum += keep ? edge : 0.0;
  dssim_sum += keep ? 1.0 - ssim : 0.0;
  pixel_sum += keep ? 1u : 0u;

  pixels[p] = vec2(b, m);
  const float s = pc.ssim_partials;
  terms[p] = vec4(keep ? 2.0 * weight * diff * sharp : 0.0, s * (-m * ds_dmu) + pc.blurred_partials * d_blurred,
                  s * (-m * ds_dsbb), s * (-m * ds_dsab));
}

void main() {
  const uint lid = gl_LocalInvocationIndex;
  const ivec2 tile = ivec2(gl_WorkGroupID.xy) * LOSS_TILE;
  const ivec2 size = ivec2(pc.width, pc.height);

  for (uint i = lid; i < SPAN * SPAN; i += LOSS_WORKGROUP_SIZE) {
    const ivec2 q = tile - R + ivec2(i % SPAN, i / SPAN);
    float a = 0.0, b = 0.0;
    if (all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size))) {
      const uint p = uint(q.y) * pc.width + uint(q.x);
      a = events[pc.events + p];
      b = events_hat(p);
    }
    s_ab[i] = vec2(a, b);
  }
  barrier();

  // Horizontal: item (row, strip) blurs LOSS_BLOCK consecutive columns of one row. Each input
  // adds to the outputs whose window holds it, taps in ascending order as in the oracle.
  if (lid < SPAN * STRIPS) {
    const uint row = lid / STRIPS, column = (lid % STRIPS) * LOSS_BLOCK;
    vec4 sums[LOSS_BLOCK];
    float sums_ab[LOSS_BLOCK];
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      sums[o] = vec4(0.0);
      sums_ab[o] = 0.0;
    }
    for (uint j = 0; j < WINDOW; ++j) {
      const vec2 v = s_ab[row * SPAN + column + j];
      const vec4 stats = vec4(v, v * v);
      const float ab = v.x * v.y;
      for (uint o = 0; o < LOSS_BLOCK; ++o) {
        const uint k = j - o;  // wraps for j < o, which k < TAPS rejects
        if (k < LOSS_SSIM_TAPS) {
          sums[o] += pc.transform.taps[k] * stats;
          sums_ab[o] += pc.transform.taps[k] * ab;
        }
      }
    }
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      s_rows[row * LOSS_TILE + column + o] = sums[o];
      s_rows_ab[row * LOSS_TILE + column + o] = sums_ab[o];
    }
  }
  barrier();

  // Vertical: item (column, strip) blurs LOSS_BLOCK consecutive rows of one column, then does
  // those pixels' SSIM and L2 terms.
  float edge_sum = 0.0, dssim_sum = 0.0;
  uint pixel_sum = 0;
  if (lid < LOSS_TILE * STRIPS) {
    const uint column = lid % LOSS_TILE, row = (lid / LOSS_TILE) * LOSS_BLOCK;
    vec4 sums[LOSS_BLOCK];
    float sums_ab[LOSS_BLOCK];
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      sums[o] = vec4(0.0);
      sums_ab[o] = 0.0;
    }
    for (uint j = 0; j < WINDOW; ++j) {
      const vec4 stats = s_rows[(row + j) * LOSS_TILE + column];
      const float ab = s_rows_ab[(row + j) * LOSS_TILE + column];
      for (uint o = 0; o < LOSS_BLOCK; ++o) {
        const uint k = j - o;
        if (k < LOSS_SSIM_TAPS) {
          sums[o] += pc.transform.taps[k] * stats;
          sums_ab[o] += pc.transform.taps[k] * ab;
        }
      }
    }
    for (uint o = 0; o < LOSS_BLOCK; ++o) {
      const ivec2 q = tile + ivec2(column, row + o);
      if (all(lessThan(q, size)))
        pixel(q, sums[o], sums_ab[o], s_ab[(row + o + R) * SPAN + column + R], edge_sum, dssim_sum, pixel_sum);
    }
  }

  // Tile sums: subgroup sums, then the subgroups in index order, all in a fixed order.
  edge_sum = subgroupAdd(edge_sum);
  dssim_sum = subgroupAdd(dssim_sum);
  pixel_sum = subgroupAdd(pixel_sum);
  if (subgroupElect()) {
    s_edge[gl_SubgroupID] = edge_sum;
    s_dssim[gl_SubgroupID] = dssim_sum;
    s_pixels[gl_SubgroupID] = pixel_sum;
  }
  barrier();
  if (lid == 0) {
    vec4 partial = vec4(0.0);
    uint count = 0;
    for (uint s = 0; s < gl_NumSubgroups; ++s) {
      partial.x += s_edge[s];
      partial.y += s_dssim[s];
      count += s_pixels[s];
    }
    partial.z = float(count);
    terms[pc.width * pc.height + gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x] = partial;
  }
}
