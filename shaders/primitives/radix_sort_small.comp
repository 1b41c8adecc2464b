#version 460
// The whole stable LSD radix sort in one workgroup, one round of workgroup scans a pass (a stable
// sort by the same bits: the tiled sort's permutation). Pairs ping-pong between the caller's
// buffers and the scratch ones; an odd pass count ends with a copy back.
#extension GL_GOOGLE_include_directive : require

#include "primitives/radix_sort_shared.h"
#define WORKGROUP_SCAN_SIZE RADIX_WORKGROUP_SIZE
#include "common/compute.glsl"
#include "common/workgroup_scan.glsl"
#include "primitives/radix_digits.glsl"

layout(local_size_x = RADIX_WORKGROUP_SIZE) in;
// coherent: one pass reads what other invocations scattered in the pass before.
layout(std430, binding = RADIX_SMALL_BINDING_KEYS) coherent buffer Keys { uint keys[]; };
layout(std430, binding = RADIX_SMALL_BINDING_VALUES) coherent buffer Values { uint values[]; };
layout(std430, binding = RADIX_SMALL_BINDING_KEYS_SCRATCH) coherent buffer KeysScratch { uint keys_scratch[]; };
layout(std430, binding = RADIX_SMALL_BINDING_VALUES_SCRATCH) coherent buffer ValuesScratch { uint values_scratch[]; };
layout(push_constant) uniform Push { RadixSmallPush pc; };

shared uvec4 s_totals[2];  // digit totals, packed as PackedDigits (count < 65536)

// Buffers cannot be passed to functions, so the pass body is written once for each direction.
// Invocation i (in subgroup order) owns the pairs [i * per, (i + 1) * per): "earlier invocation,
// then earlier pair" is input order, so ranking by the exclusive sums of the per-invocation digit
// counts is stable, and one pass takes one round of workgroup scans.
#define RADIX_SMALL_PASS(KEYS_IN, VALUES_IN, KEYS_OUT, VALUES_OUT)                                  \
  {                                                                                                 \
    PackedDigits mine = PackedDigits(uvec4(0), uvec4(0));                                           \
    for (uint index = first; index < last; ++index) {                                               \
      const PackedDigits one = packed_digit_one((KEYS_IN[index] >> shift) & mask);                  \
      mine.low += one.low;                                                                          \
      mine.high += one.high;                                                                        \
    }                                                                                               \
    PackedDigits rank;                                                                              \
    rank.low = workgroup_exclusive_add4(mine.low);                                                  \
    rank.high = workgroup_exclusive_add4(mine.high);                                                \
    if (subgroup_ordered_index() == RADIX_WORKGROUP_SIZE - 1) {                                     \
      s_totals[0] = rank.low + mine.low;                                                            \
      s_totals[1] = rank.high + mine.high;                                                          \
    }                                                                                               \
    barrier();                                                                                      \
    const PackedDigits totals = PackedDigits(s_totals[0], s_totals[1]);                            \
    /* Digit bases: the exclusive sum of the totals over the digits below. */                       \
    uint base[RADIX_BINS];                                                                          \
    uint running = 0;                                                                               \
    for (uint digit = 0; digit < RADIX_BINS; ++digit) {                                             \
      base[digit] = running + packed_digit_get(rank, digit);                                        \
      running += packed_digit_get(totals, digit);                                                   \
    }                                                                                               \
    for (uint index = first; index < last; ++index) {                                               \
      const uint key = KEYS_IN[index];                                                              \
      const uint digit = (key >> shift) & mask;                                                     \
      const uint destination = base[digit]++;                                                       \
      KEYS_OUT[destination] = key;                                                                  \
      VALUES_OUT[destination] = VALUES_IN[index];                                                   \
    }                                                                                               \
    memoryBarrierBuffer();                                                                          \
    barrier();                                                                                      \
  }

void main() {
  const uint per = (pc.count + RADIX_WORKGROUP_SIZE - 1) / RADIX_WORKGROUP_SIZE;
  const uint first = min(pc.count, subgroup_ordered_index() * per), last = min(pc.count, first + per);
  for (uint pass = 0; pass < pc.pass_count; ++pass) {
    const uint shift = pass * RADIX_DIGIT_BITS;
    const uint mask = (1u << min(RADIX_DIGIT_BITS, pc.key_bits - shift)) - 1u;
    if (pass % 2 == 0)
      RADIX_SMALL_PASS(keys, values, keys_scratch, values_scratch)
    else
      RADIX_SMALL_PASS(keys_scratch, values_scratch, keys, values)
  }
  if (pc.pass_count % 2 == 1) {
    for (uint index = gl_LocalInvocationIndex; index < pc.count; index += RADIX_WORKGROUP_SIZE) {
      keys[index] = keys_scratch[index];
      values[index] = values_scratch[index];
    }
  }
}
