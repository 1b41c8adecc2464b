#ifndef E2EGS_SHADERS_PRIMITIVES_RADIX_SORT_SHARED_H
#define E2EGS_SHADERS_PRIMITIVES_RADIX_SORT_SHARED_H
// Stable least-significant-digit radix sort of (uint32 key, uint32 value) pairs, 4 bits a pass.
// Each pass: radix_histogram counts digits per tile into hist[digit * tile_count + tile]; an
// exclusive scan of hist (digit-major, so tiles keep their order) gives every (digit, tile) its
// first output slot; radix_scatter ranks each tile's elements stably and writes them there.

#include "common/shared.h"

#define RADIX_WORKGROUP_SIZE 256
#define RADIX_ITEMS_PER_THREAD 8
#define RADIX_TILE_ELEMENTS (RADIX_WORKGROUP_SIZE * RADIX_ITEMS_PER_THREAD)
#define RADIX_DIGIT_BITS 4
#define RADIX_BINS 16

// radix_sort_small: every pass of a sort in one workgroup, for counts where the three dispatches
// a pass of the tiled sort takes cost more than the sorting (a few thousand Gaussians' depths: 8
// passes, 32 dispatches). Its digit counts are packed 16 bits each, so it takes at most 65535.
#define RADIX_SMALL_MAX_ELEMENTS 16384
#define RADIX_SMALL_BINDING_KEYS 0
#define RADIX_SMALL_BINDING_VALUES 1
#define RADIX_SMALL_BINDING_KEYS_SCRATCH 2
#define RADIX_SMALL_BINDING_VALUES_SCRATCH 3
// radix_histogram
#define RADIX_HIST_BINDING_KEYS 0
#define RADIX_HIST_BINDING_HISTOGRAM 1
// radix_scatter
#define RADIX_SCATTER_BINDING_KEYS_IN 0
#define RADIX_SCATTER_BINDING_VALUES_IN 1
#define RADIX_SCATTER_BINDING_OFFSETS 2
#define RADIX_SCATTER_BINDING_KEYS_OUT 3
#define RADIX_SCATTER_BINDING_VALUES_OUT 4

SHARED_BEGIN
struct RadixPush {
  uint count;       // pairs to sort
  uint tile_count;  // ceil(count / RADIX_TILE_ELEMENTS)
  uint shift;       // lowest key bit of this pass's digit
  uint digit_mask;  // (1 << bits of this pass) - 1; the last pass may use fewer than 4 bits
};
SHARED_END
SHARED_CHECK_SIZE(RadixPush, 16);
SHARED_CHECK_OFFSET(RadixPush, shift, 8);

SHARED_BEGIN
struct RadixSmallPush {
  uint count;       // pairs to sort, at most RADIX_SMALL_MAX_ELEMENTS
  uint key_bits;    // 1..32
  uint pass_count;  // ceil(key_bits / RADIX_DIGIT_BITS)
};
SHARED_END
SHARED_CHECK_SIZE(RadixSmallPush, 12);
SHARED_CHECK_OFFSET(RadixSmallPush, pass_count, 8);

#endif
