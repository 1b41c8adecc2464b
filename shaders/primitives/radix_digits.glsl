#ifndef E2EGS_SHADERS_PRIMITIVES_RADIX_DIGITS_GLSL
#define E2EGS_SHADERS_PRIMITIVES_RADIX_DIGITS_GLSL
// Digit counters packed two to a uint (16 bits each, a tile holds at most 2048 < 65536 of one
// digit): digits 0..7 live in `low`, 8..15 in `high`. Vector compares instead of dynamic array
// indexing keep the counters in registers.

struct PackedDigits {
  uvec4 low;
  uvec4 high;
};

PackedDigits packed_digit_one(uint digit) {
  const uint shifted = 1u << ((digit & 1u) * 16u);
  const uint word = digit >> 1u;
  PackedDigits p;
  p.low = uvec4(equal(uvec4(word), uvec4(0u, 1u, 2u, 3u))) * shifted;
  p.high = uvec4(equal(uvec4(word), uvec4(4u, 5u, 6u, 7u))) * shifted;
  return p;
}

uint packed_digit_get(PackedDigits p, uint digit) {
  const uint word = digit >> 1u;
  const uint packed = word < 4u ? p.low[word] : p.high[word - 4u];
  return (packed >> ((digit & 1u) * 16u)) & 0xFFFFu;
}

#endif
